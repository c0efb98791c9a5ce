# Sparse KKT backend of hoclbf::conic (src/conic/sparse_ldl.*, kkt_sparse.*).

# The LDLᵀ factorisation is self-contained: its test compiles that one source, so it builds
# and runs even while the rest of the layer is being changed.
hoclbf_add_test(conic_sparse_ldl_test
  SOURCES sparse_ldl_test.cpp ${PROJECT_SOURCE_DIR}/src/conic/sparse_ldl.cpp
  DEPENDS Eigen3::Eigen)
target_include_directories(conic_sparse_ldl_test PRIVATE ${PROJECT_SOURCE_DIR}/src/conic)

# The backend through the internal KKT seam (kkt.hpp), against a dense LU of K₀ and the
# dense backend.
hoclbf_add_test(conic_sparse_kkt_test SOURCES kkt_sparse_test.cpp DEPENDS hoclbf::conic)
target_include_directories(conic_sparse_kkt_test PRIVATE ${PROJECT_SOURCE_DIR}/src/conic)

# The whole solver through the public API with Backend::Sparse.
hoclbf_add_test(conic_sparse_solver_test
  SOURCES solver_sparse_test.cpp ${PROJECT_SOURCE_DIR}/tools/gen/scvx_sized_problem.cpp
  DEPENDS hoclbf::conic)
target_include_directories(conic_sparse_solver_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/gen)
