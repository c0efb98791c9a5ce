# Benchmarks per layer; each file under bench/ named bench_<layer>*.cpp is added by its owner below.
foreach(layer conic conic_sparse control models rocket sim scvx)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
