# Whole SCvx solve on the Szmuk case (docs/scvx.md §7).
add_executable(bench_scvx bench_scvx.cpp)
target_link_libraries(bench_scvx PRIVATE hoclbf::scvx benchmark::benchmark hoclbf_warnings)
