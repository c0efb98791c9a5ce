set(HOCLBF_GEN_DIR ${PROJECT_SOURCE_DIR}/tools/gen)
add_executable(bench_conic bench_conic.cpp ${HOCLBF_GEN_DIR}/control_step_problem.cpp
  ${HOCLBF_GEN_DIR}/scvx_sized_problem.cpp)
target_include_directories(bench_conic PRIVATE ${HOCLBF_GEN_DIR})
target_link_libraries(bench_conic PRIVATE hoclbf::conic benchmark::benchmark hoclbf_warnings)

# A/B driver with a fingerprint of every answer and a seed range (control_step_sweep.cpp).
add_executable(control_step_sweep control_step_sweep.cpp ${HOCLBF_GEN_DIR}/control_step_problem.cpp)
target_include_directories(control_step_sweep PRIVATE ${HOCLBF_GEN_DIR})
target_link_libraries(control_step_sweep PRIVATE hoclbf::conic hoclbf_warnings)
