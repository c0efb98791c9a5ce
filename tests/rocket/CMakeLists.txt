# Rocket HOCLBF tests (docs/rocket.md): every scenario file flown end to end by the sim
# layer's closed loop (thresholds, safety functions at every step and sub-step, input limits
# at every step), the loop against an independent RK4 replay of its inputs, model mismatch
# and disturbance runs, the automatic derivatives against the closed forms of docs/method.md
# §8.1-§8.2, the glide-slope row switching and its apex below the pad, allocation-free
# stepping and setup errors, the glide-slope HOCBF's robust margin.
foreach(t rocket_scenarios_test rocket_controller_test rocket_closed_loop_test
    rocket_uncertainty_test rocket_approach_test rocket_zem_zev_test
    rocket_robust_margin_test rocket_envelope_test)
  hoclbf_add_test(${t} SOURCES ${t}.cpp DEPENDS hoclbf::io hoclbf::models hoclbf::sim)
  target_compile_definitions(${t} PRIVATE HOCLBF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios"
                                          HOCLBF_ROCKET_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
endforeach()
# The navigational planner law (docs/rocket.md §3.3): plan interpolation, re-plans, the 60°
# scenario flown with it, its scenario keys.
hoclbf_add_test(rocket_planner_test SOURCES rocket_planner_test.cpp
  DEPENDS hoclbf::io hoclbf::scvx hoclbf::models hoclbf::sim
  SLOW "RocketPlannerScenario.SixtyDegrees*")
target_compile_definitions(rocket_planner_test PRIVATE
  HOCLBF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")
# `hoclbf run` / `hoclbf compare` on rocket scenarios, through the real program.
if(TARGET hoclbf_cli)
  hoclbf_add_test(rocket_cli_test SOURCES rocket_cli_test.cpp DEPENDS nlohmann_json::nlohmann_json)
  add_dependencies(rocket_cli_test hoclbf_cli)
  target_compile_definitions(rocket_cli_test PRIVATE
    HOCLBF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios" HOCLBF_CLI="$<TARGET_FILE:hoclbf_cli>"
    HOCLBF_ROCKET_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_test(NAME rocket_cli.dump_failed_step_resolves_as_primal_infeasible
    COMMAND ${CMAKE_COMMAND} -DHOCLBF=$<TARGET_FILE:hoclbf_cli>
            -DSCENARIO=${CMAKE_CURRENT_SOURCE_DIR}/data/base_infeasible_60deg.toml
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/dump_failed
            -P ${CMAKE_CURRENT_SOURCE_DIR}/dump_failed_step.cmake)
endif()
