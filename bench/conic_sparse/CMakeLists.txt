# Sparse KKT backend benchmarks: per-iteration factor/solve on the SCvx-shaped staircase SOCP
# (tests/conic_sparse/random_conic_problems.hpp) and whole solves through the public API.
set(conic_src ${PROJECT_SOURCE_DIR}/src/conic)
add_executable(bench_conic_sparse bench_conic_sparse.cpp)
target_link_libraries(bench_conic_sparse PRIVATE hoclbf::conic benchmark::benchmark hoclbf_warnings)
target_include_directories(bench_conic_sparse PRIVATE ${conic_src}
  ${PROJECT_SOURCE_DIR}/tests/conic_sparse)
