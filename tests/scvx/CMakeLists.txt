# SCvx baseline tests (docs/scvx.md §6). One executable per file.
hoclbf_add_test(scvx_discretization_test SOURCES discretization_test.cpp DEPENDS hoclbf::scvx)
hoclbf_add_test(scvx_convergence_test SOURCES convergence_test.cpp DEPENDS hoclbf::scvx)
hoclbf_add_test(scvx_failure_test SOURCES failure_test.cpp DEPENDS hoclbf::scvx)
# The summary is checked by parsing it with nlohmann::json (an independent JSON reader).
find_package(nlohmann_json 3 REQUIRED)
hoclbf_add_test(scvx_output_test SOURCES output_test.cpp
  DEPENDS hoclbf::scvx nlohmann_json::nlohmann_json)
