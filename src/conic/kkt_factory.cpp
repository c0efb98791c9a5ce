// Backend selection for the KKT seam (kkt.hpp). Automatic picks dense up to
// Settings::dense_max_size (n + m) and sparse above it once a sparse backend is compiled in;
// without one, Automatic always picks dense and an explicit Backend::Sparse fails at setup.
#include <memory>

#include "kkt.hpp"
#include "kkt_dense.hpp"

#if __has_include("kkt_sparse.hpp")
#include "kkt_sparse.hpp"
#define HOCLBF_CONIC_HAS_SPARSE_KKT 1
#else
#define HOCLBF_CONIC_HAS_SPARSE_KKT 0
#endif

namespace hoclbf::conic::detail {

bool sparse_backend_available() noexcept {
  return HOCLBF_CONIC_HAS_SPARSE_KKT != 0;
}

std::unique_ptr<KktSolver> make_kkt_solver(Backend requested, int n, int m, int dense_max_size) {
  if (requested == Backend::Automatic) {
    requested =
        (n + m <= dense_max_size || !sparse_backend_available()) ? Backend::Dense : Backend::Sparse;
  }
  if (requested == Backend::Dense) return std::make_unique<DenseKkt>();
#if HOCLBF_CONIC_HAS_SPARSE_KKT
  if (requested == Backend::Sparse) return make_sparse_kkt_solver();
#endif
  return nullptr;
}

}  // namespace hoclbf::conic::detail
