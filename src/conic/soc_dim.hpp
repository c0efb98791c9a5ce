// Second-order-cone kernels specialised on the block dimension. Most SOC blocks in control
// programs have dimension 3 or 4 (a norm of a 2- or 3-vector); at run-time dimension the loops
// over such a block cost more in loop control than in arithmetic. A kernel written as a generic
// lambda reads its dimension as soc_dim(D, d) and is called through dispatch_soc_dim(d, …): for
// d = 3 and 4 it is instantiated with a compile-time dimension (loops fully unrolled), otherwise
// with D = 0 (run-time d). The operations and their order are the same in every instantiation.
#pragma once

#include <type_traits>

namespace hoclbf::conic::detail {

template <int Dim>
using SocDim = std::integral_constant<int, Dim>;

template <int Dim>
constexpr int soc_dim(SocDim<Dim>, int d) noexcept {
  return Dim > 0 ? Dim : d;
}

template <class F>
inline decltype(auto) dispatch_soc_dim(int d, F&& f) {
  switch (d) {
    case 3:
      return f(SocDim<3>{});
    case 4:
      return f(SocDim<4>{});
    default:
      return f(SocDim<0>{});
  }
}

}  // namespace hoclbf::conic::detail
