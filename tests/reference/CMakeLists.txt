# CVXOPT reference suite: tools/gen/cvxopt_reference.py writes ≥ 500 random feasible conic
# problems (plus examples/problems) with CVXOPT's solutions into the build tree, as a CTest
# fixture; test_cvxopt_reference solves every file with hoclbf::conic and compares.
set(HOCLBF_PYTHON3 /usr/bin/python3 CACHE FILEPATH
    "Python interpreter with cvxopt and numpy, for the CVXOPT reference suite")
execute_process(
  COMMAND ${HOCLBF_PYTHON3} -c "import cvxopt, numpy; print(cvxopt.__version__)"
  RESULT_VARIABLE cvxopt_rc OUTPUT_VARIABLE cvxopt_version ERROR_VARIABLE cvxopt_error
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_STRIP_TRAILING_WHITESPACE)
if(NOT cvxopt_rc EQUAL 0)
  message(FATAL_ERROR
    "tests/reference: '${HOCLBF_PYTHON3}' cannot import cvxopt and numpy (${cvxopt_error}).\n"
    "The CVXOPT reference suite needs Debian's python3-cvxopt and python3-numpy:\n"
    "  sudo apt-get install python3-cvxopt python3-numpy   (scripts/deps.sh does this)\n"
    "or point -DHOCLBF_PYTHON3=<python with cvxopt>, or configure with -DHOCLBF_BUILD_TESTS=OFF.")
endif()
message(STATUS "CVXOPT reference suite: ${HOCLBF_PYTHON3}, cvxopt ${cvxopt_version}")

set(HOCLBF_CVXOPT_SEED 20250101 CACHE STRING "Seed of the CVXOPT reference problems")
set(HOCLBF_CVXOPT_COUNT 520 CACHE STRING "Number of random CVXOPT reference problems")
set(reference_dir ${CMAKE_CURRENT_BINARY_DIR}/cvxopt)

# --skip-if-current: the output is a pure function of script, seed, count, cvxopt version and
# example files, so an unchanged stamp means regenerating would write the same bytes.
add_test(NAME reference.cvxopt_generate
  COMMAND ${HOCLBF_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/gen/cvxopt_reference.py ${reference_dir}
          --seed ${HOCLBF_CVXOPT_SEED} --count ${HOCLBF_CVXOPT_COUNT}
          --examples ${PROJECT_SOURCE_DIR}/examples/problems --skip-if-current)
# The whole suite is labelled slow (on a clean build the generation alone is about two minutes
# of Python), so the sanitizer run leaves it out.
set_tests_properties(reference.cvxopt_generate PROPERTIES
  FIXTURES_SETUP cvxopt_reference TIMEOUT 900 LABELS slow)

# Not hoclbf_add_test: the discovered tests need FIXTURES_REQUIRED.
add_executable(test_cvxopt_reference test_cvxopt_reference.cpp)
target_link_libraries(test_cvxopt_reference PRIVATE
  hoclbf_test_support hoclbf::io hoclbf::conic hoclbf_warnings)
target_compile_definitions(test_cvxopt_reference PRIVATE
  HOCLBF_CVXOPT_REFERENCE_DIR="${reference_dir}"
  HOCLBF_CVXOPT_REFERENCE_MIN=500)
gtest_discover_tests(test_cvxopt_reference DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED cvxopt_reference LABELS slow)
