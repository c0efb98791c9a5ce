# Scenario files and run outputs (docs/scenarios.md, docs/simulation.md).
if(TARGET hoclbf_io AND TARGET hoclbf_sim)
  hoclbf_add_test(test_io_scenario SOURCES test_scenario.cpp DEPENDS hoclbf::io hoclbf::sim)
  hoclbf_add_test(test_io_run_output SOURCES test_run_output.cpp DEPENDS hoclbf::io hoclbf::sim)
endif()
