cmake_minimum_required(VERSION 3.25)
project(hoclbf VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(HOCLBF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HOCLBF_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HOCLBF_BUILD_APPS "Build the hoclbf command-line program" ON)
option(HOCLBF_BUILD_EXAMPLES "Build the compiled examples of examples/cpp (CTest: example_*)" ON)
option(HOCLBF_WERROR "Treat compiler warnings as errors (CI)" OFF)

# AVX2 for the conic solver's translation units (no FMA: the arithmetic, and so every iterate,
# stays the same as the baseline build's; only the vector width changes). Default: on when the
# configuring machine's CPU has AVX2, so the library is built for the machine it runs on; turn
# it off to build a library for an older x86-64. docs/performance.md has the gain.
include(CheckCXXSourceRuns)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  check_cxx_source_runs("int main() { return __builtin_cpu_supports(\"avx2\") ? 0 : 1; }"
    HOCLBF_HOST_HAS_AVX2)
endif()
if(NOT HOCLBF_HOST_HAS_AVX2)
  set(HOCLBF_HOST_HAS_AVX2 OFF)
endif()
option(HOCLBF_AVX2 "Compile the conic solver for AVX2 (x86-64)" ${HOCLBF_HOST_HAS_AVX2})

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus REQUIRED)

# Every target of the project compiles with these warnings; the build must stay clean.
add_library(hoclbf_warnings INTERFACE)
target_compile_options(hoclbf_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(HOCLBF_WERROR)
  # Build tree only: the exported target must not make a consumer's build fail on warnings.
  target_compile_options(hoclbf_warnings INTERFACE $<BUILD_INTERFACE:-Werror>)
endif()
install(TARGETS hoclbf_warnings EXPORT hoclbfTargets)

# One static library per layer (design.md); the umbrella target hoclbf::hoclbf links them all.
# Each layer folder owns its CMakeLists.txt and calls hoclbf_add_layer.
function(hoclbf_add_layer name)
  cmake_parse_arguments(L "" "" "SOURCES;DEPENDS" ${ARGN})
  add_library(hoclbf_${name} STATIC ${L_SOURCES})
  add_library(hoclbf::${name} ALIAS hoclbf_${name})
  target_include_directories(hoclbf_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(hoclbf_${name} PUBLIC Eigen3::Eigen ${L_DEPENDS} PRIVATE hoclbf_warnings)
  # The library never reads errno: without this, every std::sqrt carries a call path for
  # negative arguments and no loop containing one is vectorised (conic solver, docs/conic.md).
  target_compile_options(hoclbf_${name} PRIVATE -fno-math-errno)
  if(HOCLBF_AVX2 AND name STREQUAL "conic")
    # Only the conic units get -mavx2. Eigen's configuration must still agree across all units of
    # a program (Problem, Result and the KKT workspaces cross between them, and the linker keeps
    # one copy of each inline Eigen function), so these units are pinned to the defaults of a
    # plain x86-64 compile: EIGEN_MAX_ALIGN_BYTES=16 (the AVX2 code then uses unaligned loads;
    # it also caps EIGEN_MAX_STATIC_ALIGN_BYTES, so fixed-size members keep their layout) and heap
    # blocks from plain malloc (EIGEN_MALLOC_ALREADY_ALIGNED=1; otherwise Eigen gives AVX units
    # 32-byte blocks behind a header that std::free in the other units does not know). PRIVATE:
    # consumers keep Eigen's defaults and their ABI (one compiled with -mavx or wider has 32-byte
    # defaults and must define EIGEN_MAX_ALIGN_BYTES=16 itself, as with any plain x86-64 build;
    # one compiled with AddressSanitizer must define EIGEN_MALLOC_ALREADY_ALIGNED=1, because
    # Eigen then switches to its own aligned allocator: the asan-ubsan preset does).
    target_compile_options(hoclbf_${name} PRIVATE -mavx2)
    target_compile_definitions(hoclbf_${name} PRIVATE EIGEN_MAX_ALIGN_BYTES=16
      EIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
  set_target_properties(hoclbf_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS hoclbf_${name} EXPORT hoclbfTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

add_subdirectory(src)

add_library(hoclbf INTERFACE)
add_library(hoclbf::hoclbf ALIAS hoclbf)
target_link_libraries(hoclbf INTERFACE ${HOCLBF_LAYER_TARGETS})
install(TARGETS hoclbf EXPORT hoclbfTargets)
install(DIRECTORY include/hoclbf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT hoclbfTargets NAMESPACE hoclbf:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hoclbf)
configure_package_config_file(cmake/hoclbfConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hoclbfConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hoclbf)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hoclbfConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hoclbfConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/hoclbfConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hoclbf)

if(HOCLBF_BUILD_APPS)
  add_subdirectory(apps/hoclbf)
endif()
if(HOCLBF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(HOCLBF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(HOCLBF_BUILD_EXAMPLES)
  enable_testing()
  add_subdirectory(examples/cpp)
endif()
