# SCvx baseline tests (docs/scvx.md §6). One executable per file.
hoclbf_add_test(scvx_discretization_test SOURCES discretization_test.cpp DEPENDS hoclbf::scvx)
# Whole SCvx solves: about 30 s in Release, so labelled slow (not run under the sanitizers).
hoclbf_add_test(scvx_convergence_test SOURCES convergence_test.cpp DEPENDS hoclbf::scvx SLOW "*")
# The default SCvx* on node counts, objectives and 20 dispersed starts (about 40 s of CPU in
# Release): slow.
hoclbf_add_test(scvx_robustness_test SOURCES robustness_test.cpp DEPENDS hoclbf::scvx SLOW "*")
# The continuous-time check against closed-form between-node extrema (fast, no solve).
hoclbf_add_test(scvx_path_check_test SOURCES path_check_test.cpp DEPENDS hoclbf::scvx)
hoclbf_add_test(scvx_failure_test SOURCES failure_test.cpp DEPENDS hoclbf::scvx)
# The summary is checked by parsing it with nlohmann::json (an independent JSON reader).
find_package(nlohmann_json 3 REQUIRED)
hoclbf_add_test(scvx_output_test SOURCES output_test.cpp
  DEPENDS hoclbf::scvx hoclbf::io nlohmann_json::nlohmann_json)
# The SCvx scenario schema (io::parse_scvx_scenario) and its vehicle ranges against the rocket
# scenario reader's, on copies of the shipped scenario files.
hoclbf_add_test(scvx_scenario_test SOURCES scenario_test.cpp DEPENDS hoclbf::io)
target_compile_definitions(scvx_scenario_test PRIVATE
  HOCLBF_SCENARIOS="${PROJECT_SOURCE_DIR}/scenarios")
# The hoclbf executable on a small scenario file and on bad copies of it (needs the CLI).
if(TARGET hoclbf_cli)
  hoclbf_add_test(scvx_cli_test SOURCES cli_test.cpp
    DEPENDS hoclbf::scvx nlohmann_json::nlohmann_json)
  target_compile_definitions(scvx_cli_test PRIVATE
    HOCLBF_CLI="$<TARGET_FILE:hoclbf_cli>"
    HOCLBF_SCVX_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_dependencies(scvx_cli_test hoclbf_cli)
endif()
