# Per-step time of the rocket HOCLBF controller (derivatives + program update + solve) over a
# whole landing, and the time of a whole closed-loop landing (docs/rocket.md §6).
add_executable(bench_rocket bench_rocket.cpp)
target_link_libraries(bench_rocket PRIVATE hoclbf::io hoclbf::sim hoclbf::models
  benchmark::benchmark hoclbf_warnings)
target_compile_definitions(bench_rocket PRIVATE
  HOCLBF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
