# Compiled examples: short programs a new user can read top to bottom. Each one checks its own
# result and exits non-zero when it is wrong; CTest runs them as the tests example_<name>.
function(hoclbf_add_example name)
  add_executable(example_${name} ${name}.cpp)
  target_link_libraries(example_${name} PRIVATE ${ARGN} hoclbf_warnings)
  add_test(NAME example_${name} COMMAND example_${name})
  set_tests_properties(example_${name} PROPERTIES LABELS example TIMEOUT 120)
endfunction()

hoclbf_add_example(solver hoclbf::conic)
hoclbf_add_example(quickstart hoclbf::hoclbf)
hoclbf_add_example(double_integrator hoclbf::hoclbf)
hoclbf_add_example(custom_plant hoclbf::hoclbf)
hoclbf_add_example(registered_model hoclbf::hoclbf)

# docs/control.md §1 shows double_integrator.cpp verbatim; this keeps the two the same.
add_test(NAME docs_control_example_matches_source
  COMMAND ${CMAKE_COMMAND} -DDOC=${PROJECT_SOURCE_DIR}/docs/control.md
          -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/double_integrator.cpp
          "-DMARKER=## 1. A complete short example"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_example.cmake)
# The README's example is quickstart.cpp, verbatim.
add_test(NAME docs_readme_example_matches_source
  COMMAND ${CMAKE_COMMAND} -DDOC=${PROJECT_SOURCE_DIR}/README.md
          -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/quickstart.cpp
          "-DMARKER=## Using the library"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_example.cmake)
