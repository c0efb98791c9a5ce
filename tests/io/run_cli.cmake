# Runs `hoclbf` once and checks what a user sees (see tests/io/CMakeLists.txt):
#   CLI            the binary
#   ARGS           its arguments, '|'-separated
#   EXPECT_EXIT    required exit code
#   EXPECT_STATUS  if set: the result JSON must parse and its "status" must equal this
#   EXPECT_OBJECTIVE  if set: |objective - this| <= 1e-6 * max(1, |this|)
#   EXPECT_STDERR  if set: stderr must be exactly one line containing this text
#   OUTPUT         if set: the result JSON is read from this file instead of stdout
#   CHECKER        check_result_json, which parses the JSON and compares status and objective
#   WORK_DIR       scratch directory for this test
string(REPLACE "|" ";" args "${ARGS}")
if(OUTPUT)
  file(REMOVE "${OUTPUT}")
endif()
execute_process(COMMAND "${CLI}" ${args}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "exit code ${rc}\nstdout:\n${out}\nstderr:\n${err}")
if(NOT rc STREQUAL "${EXPECT_EXIT}")
  message(FATAL_ERROR "expected exit code ${EXPECT_EXIT}, got ${rc}")
endif()
if(EXPECT_STATUS)
  set(json_file "${OUTPUT}")
  if(OUTPUT)
    if(NOT EXISTS "${OUTPUT}")
      message(FATAL_ERROR "--output file ${OUTPUT} was not written")
    endif()
  else()
    set(json_file "${WORK_DIR}/stdout.json")
    file(WRITE "${json_file}" "${out}")
  endif()
  # CMake has no floating point: the JSON checks run in a small C++ program.
  execute_process(COMMAND "${CHECKER}" "${json_file}" "${EXPECT_STATUS}" ${EXPECT_OBJECTIVE}
    RESULT_VARIABLE check_rc OUTPUT_VARIABLE check_out ERROR_VARIABLE check_out)
  if(NOT check_rc EQUAL 0)
    message(FATAL_ERROR "result check failed: ${check_out}")
  endif()
endif()
if(NOT "${EXPECT_STDERR}" STREQUAL "")
  string(STRIP "${err}" err_stripped)
  string(FIND "${err_stripped}" "\n" newline)
  if(NOT newline EQUAL -1)
    message(FATAL_ERROR "expected a one-line error, got:\n${err}")
  endif()
  string(FIND "${err_stripped}" "${EXPECT_STDERR}" found)
  if(found EQUAL -1)
    message(FATAL_ERROR "stderr does not contain '${EXPECT_STDERR}'")
  endif()
  if(NOT "${out}" STREQUAL "")
    message(FATAL_ERROR "expected nothing on stdout on error, got:\n${out}")
  endif()
endif()
