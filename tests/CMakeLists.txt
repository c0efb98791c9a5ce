# Shared test support: heap-allocation counting for the real-time-path tests.
add_library(hoclbf_test_support STATIC support/allocation_counter.cpp)
target_include_directories(hoclbf_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(hoclbf_test_support PUBLIC GTest::gtest GTest::gtest_main PRIVATE hoclbf_warnings)

# hoclbf_add_test(<name> SOURCES ... DEPENDS ...): one GoogleTest executable, tests discovered.
function(hoclbf_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPENDS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE hoclbf_test_support ${T_DEPENDS} hoclbf_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

# Test folders mirror the layers; each owns its CMakeLists.txt.
foreach(layer conic conic_sparse reference math control models rocket sim io io_scenario scvx install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
