# Closed-loop simulator tests (docs/simulation.md).
if(TARGET hoclbf_sim)
  hoclbf_add_test(test_sim_closed_loop SOURCES test_closed_loop.cpp DEPENDS hoclbf::sim)
endif()

# The shipped scenario files through loader + loop with the real controller.
if(TARGET hoclbf_sim AND TARGET hoclbf_io)
  hoclbf_add_test(test_sim_scenarios SOURCES test_scenarios.cpp DEPENDS hoclbf::io hoclbf::sim)
  target_compile_definitions(test_sim_scenarios PRIVATE
    HOCLBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Figure 2 and the generic run plot from a produced CSV (needs /usr/bin/python3 + matplotlib;
# skipped with code 77 when matplotlib is missing).
if(TARGET hoclbf_cli AND EXISTS /usr/bin/python3)
  foreach(plot example1:plot_example1 adaptive_cruise:plot_run)
    string(REPLACE ":" ";" parts ${plot})
    list(GET parts 0 scenario)
    list(GET parts 1 script)
    add_test(NAME sim_plot_${script}_${scenario}
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_plot_test.py
        $<TARGET_FILE:hoclbf_cli> ${PROJECT_SOURCE_DIR}/scenarios/${scenario}.toml
        ${PROJECT_SOURCE_DIR}/tools/plot/${script}.py
        ${CMAKE_CURRENT_BINARY_DIR}/plot_${script}_${scenario} 20)
    set_tests_properties(sim_plot_${script}_${scenario} PROPERTIES SKIP_RETURN_CODE 77
      TIMEOUT 300)
  endforeach()
endif()

# Gusts and sensing noise against their analytic statistics (docs/simulation.md §Uncertainty).
if(TARGET hoclbf_sim)
  hoclbf_add_test(test_sim_uncertainty SOURCES test_uncertainty.cpp DEPENDS hoclbf::sim)
endif()
