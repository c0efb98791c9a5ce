# Scenario files and run outputs (docs/scenarios.md, docs/simulation.md).
if(TARGET hoclbf_io AND TARGET hoclbf_sim)
  hoclbf_add_test(test_io_scenario SOURCES test_scenario.cpp DEPENDS hoclbf::io hoclbf::sim)
  hoclbf_add_test(test_io_run_output SOURCES test_run_output.cpp DEPENDS hoclbf::io hoclbf::sim)
  # The rocket's [controller] table in the grammar of every model (docs/scenarios.md).
  hoclbf_add_test(test_io_rocket_grammar SOURCES test_rocket_grammar.cpp
    DEPENDS hoclbf::io hoclbf::sim hoclbf::models)
  target_compile_definitions(test_io_rocket_grammar PRIVATE
    HOCLBF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
  # [plant], [disturbance], [sensing] (docs/scenarios.md).
  hoclbf_add_test(test_io_uncertainty_grammar SOURCES test_uncertainty_grammar.cpp
    DEPENDS hoclbf::io hoclbf::sim hoclbf::models)
  # Campaign files: grammar, samplers, statistics, threads (docs/campaigns.md).
  hoclbf_add_test(test_io_campaign SOURCES test_campaign.cpp
    DEPENDS hoclbf::io hoclbf::sim hoclbf::math)
  target_compile_definitions(test_io_campaign PRIVATE HOCLBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # SCvx in rocket campaigns: viability, the open-loop playback law (docs/campaigns.md §SCvx).
  hoclbf_add_test(test_io_campaign_scvx SOURCES test_campaign_scvx.cpp
    DEPENDS hoclbf::io hoclbf::sim hoclbf::scvx hoclbf::models)
  target_compile_definitions(test_io_campaign_scvx PRIVATE
    HOCLBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Bounded reads, quaternions, located cross-field errors, campaign sizes (docs/scenarios.md).
  hoclbf_add_test(test_io_input_limits SOURCES test_input_limits.cpp
    DEPENDS hoclbf::io hoclbf::sim hoclbf::models)
  target_compile_definitions(test_io_input_limits PRIVATE HOCLBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Mutated scenario, SCvx, campaign and problem files: every one a located error or a valid
  # run (label fuzz; not slow, so the sanitizer run includes it).
  if(TARGET hoclbf_scvx)
    hoclbf_add_test(test_io_input_fuzz SOURCES test_input_fuzz.cpp
      DEPENDS hoclbf::io hoclbf::sim hoclbf::scvx hoclbf::models hoclbf::conic LABELS fuzz)
    target_compile_definitions(test_io_input_fuzz PRIVATE
      HOCLBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()
# Output folders through the real program: replaced whole, foreign files refused unless --force,
# --dump-failed checked before the run, SCvx names kept under results/ (docs/simulation.md).
if(TARGET hoclbf_cli)
  hoclbf_add_test(test_cli_outputs SOURCES test_cli_outputs.cpp)
  add_dependencies(test_cli_outputs hoclbf_cli)
  target_compile_definitions(test_cli_outputs PRIVATE
    HOCLBF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios" HOCLBF_CLI="$<TARGET_FILE:hoclbf_cli>")
endif()
