# Shared test support: heap-allocation counting for the real-time-path tests.
add_library(hoclbf_test_support STATIC support/allocation_counter.cpp)
target_include_directories(hoclbf_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(hoclbf_test_support PUBLIC GTest::gtest GTest::gtest_main PRIVATE hoclbf_warnings)

# hoclbf_add_test(<name> SOURCES ... DEPENDS ... [SLOW <gtest filter>] [LABELS <labels>]): one
# GoogleTest executable, tests discovered; LABELS go to every one of its tests. The tests
# matching the SLOW filter ('*' for all of them) get the
# CTest label `slow`, which the sanitizer run leaves out (CMakePresets.json, test preset
# asan-ubsan): tests that take seconds in Release and many times that under the sanitizers.
function(hoclbf_add_test name)
  cmake_parse_arguments(T "" "SLOW;LABELS" "SOURCES;DEPENDS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE hoclbf_test_support ${T_DEPENDS} hoclbf_warnings)
  if(T_SLOW)
    gtest_discover_tests(${name} TEST_FILTER "${T_SLOW}" DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT 900 LABELS slow)
    if(NOT T_SLOW STREQUAL "*")
      gtest_discover_tests(${name} TEST_FILTER "-${T_SLOW}" DISCOVERY_TIMEOUT 60
        PROPERTIES TIMEOUT 900)
    endif()
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS "${T_LABELS}")
  endif()
endfunction()

# Test folders mirror the layers; each owns its CMakeLists.txt.
foreach(layer conic conic_sparse reference math control models rocket sim io io_scenario campaign scvx install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
