# Conic problem files: round trips and error messages (test_conic_json.cpp), and the
# `hoclbf solve` command run as a user would (run_cli.cmake).
hoclbf_add_test(test_io_conic_json SOURCES test_conic_json.cpp DEPENDS hoclbf::io GTest::gmock)
# Whole-file writes through a temporary and a rename (atomic_file.hpp).
hoclbf_add_test(test_io_atomic_file SOURCES test_atomic_file.cpp DEPENDS hoclbf::io)
# Output folders replaced as one unit, foreign files refused, SIGTERM mid-write (output_folder.hpp).
hoclbf_add_test(test_io_output_folder SOURCES test_output_folder.cpp DEPENDS hoclbf::io)

if(TARGET hoclbf_cli)
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(check_result_json check_result_json.cpp)
  target_link_libraries(check_result_json PRIVATE nlohmann_json::nlohmann_json hoclbf_warnings)
  set(examples ${PROJECT_SOURCE_DIR}/examples/problems)
  set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)
  # hoclbf_cli_test(<name> ARGS a|b|c EXIT <code> [STATUS s] [OBJECTIVE v] [STDERR text]
  #                 [OUTPUT file]): runs the built binary with ARGS ('|'-separated) and checks
  #                 the exit code, the result JSON and the error line (run_cli.cmake).
  function(hoclbf_cli_test name)
    cmake_parse_arguments(C "" "ARGS;EXIT;STATUS;OBJECTIVE;STDERR;OUTPUT" "" ${ARGN})
    set(work ${CMAKE_CURRENT_BINARY_DIR}/cli/${name})
    file(MAKE_DIRECTORY ${work})
    add_test(NAME ${name}
      COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:hoclbf_cli> "-DARGS=${C_ARGS}"
              -DCHECKER=$<TARGET_FILE:check_result_json> -DWORK_DIR=${work}
              -DEXPECT_EXIT=${C_EXIT} "-DEXPECT_STATUS=${C_STATUS}"
              "-DEXPECT_OBJECTIVE=${C_OBJECTIVE}" "-DEXPECT_STDERR=${C_STDERR}"
              "-DOUTPUT=${C_OUTPUT}" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
    set_tests_properties(${name} PROPERTIES TIMEOUT 120)
  endfunction()

  # Optimum of the product-mix LP by hand: vertex x = (2, 6), objective -3*2 - 5*6 = -36.
  hoclbf_cli_test(cli.solve_lp_example_prints_analytic_optimum
    ARGS "solve|${examples}/lp_production.json" EXIT 0 STATUS solved OBJECTIVE -36)
  hoclbf_cli_test(cli.solve_qp_example_is_solved
    ARGS "solve|${examples}/qp_portfolio.json" EXIT 0 STATUS solved)
  hoclbf_cli_test(cli.solve_control_step_example_is_solved
    ARGS "solve|${examples}/control_step.json" EXIT 0 STATUS solved)
  hoclbf_cli_test(cli.solve_infeasible_example_exits_2
    ARGS "solve|${examples}/infeasible_budget.json" EXIT 2 STATUS primal_infeasible)
  hoclbf_cli_test(cli.solve_writes_output_file
    ARGS "solve|${examples}/lp_production.json|--output|${CMAKE_CURRENT_BINARY_DIR}/cli/cli_lp_result.json"
    EXIT 0 STATUS solved OBJECTIVE -36 OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/cli/cli_lp_result.json)
  hoclbf_cli_test(cli.solve_sparse_backend_option_is_used
    ARGS "solve|${examples}/lp_production.json|--backend|sparse" EXIT 0 STATUS solved OBJECTIVE -36)
  hoclbf_cli_test(cli.solve_nan_in_file_exits_1_naming_field
    ARGS "solve|${data}/nan_value.json" EXIT 1 STDERR "nan_value.json:7: A.vals[3]: is NaN")
  hoclbf_cli_test(cli.solve_zero_size_cone_exits_1_naming_field
    ARGS "solve|${data}/zero_cone.json" EXIT 1 STDERR "zero_cone.json:9: cones[1].dim: must be ≥ 1, got 0")
  hoclbf_cli_test(cli.solve_malformed_json_exits_1
    ARGS "solve|${data}/malformed.json" EXIT 1 STDERR "JSON syntax error")
  hoclbf_cli_test(cli.solve_missing_file_exits_1
    ARGS "solve|${CMAKE_CURRENT_BINARY_DIR}/no_such_problem.json" EXIT 1
    STDERR "no_such_problem.json: cannot open the problem file (No such file or directory)")
  # An endless stream is refused at the size limit (docs/scenarios.md §Limits), not read forever.
  hoclbf_cli_test(cli.solve_dev_zero_exits_1_at_the_size_limit
    ARGS "solve|/dev/zero" EXIT 1 STDERR "/dev/zero: the file is larger than the limit of problem files, 256 MiB")
  hoclbf_cli_test(cli.run_dev_zero_exits_1_at_the_size_limit
    ARGS "run|/dev/zero" EXIT 1 STDERR "/dev/zero: the file is larger than the limit of scenario files, 16 MiB")
endif()
