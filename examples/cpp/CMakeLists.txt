# Compiled examples: short programs a new user can read top to bottom. Each one checks its own
# result and exits non-zero when it is wrong; CTest runs them as the tests example_<name>.
function(hoclbf_add_example name)
  add_executable(example_${name} ${name}.cpp)
  target_link_libraries(example_${name} PRIVATE ${ARGN} hoclbf_warnings)
  add_test(NAME example_${name} COMMAND example_${name})
  set_tests_properties(example_${name} PROPERTIES LABELS example TIMEOUT 120)
endfunction()

hoclbf_add_example(solver hoclbf::conic)
hoclbf_add_example(double_integrator hoclbf::control)
