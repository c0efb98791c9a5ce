#include "sparse_ldl.hpp"

#include <Eigen/OrderingMethods>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

namespace hoclbf::conic::detail {

namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("SparseLdl::analyze: " + what);
}

}  // namespace

void SparseLdl::check_input(const SparseMatrix& upper, std::span<const int> signs) {
  if (upper.rows() != upper.cols()) {
    fail("matrix must be square, got " + std::to_string(upper.rows()) + "x" +
         std::to_string(upper.cols()));
  }
  if (!upper.isCompressed()) fail("matrix must be compressed");
  const int n = static_cast<int>(upper.rows());
  if (static_cast<int>(signs.size()) != n) {
    fail("signs has " + std::to_string(signs.size()) + " entries, matrix has " + std::to_string(n) +
         " rows");
  }
  for (int i = 0; i < n; ++i) {
    if (signs[i] != 1 && signs[i] != -1) {
      fail("signs[" + std::to_string(i) + "] = " + std::to_string(signs[i]) + ", must be +1 or -1");
    }
  }
  const int* Ap = upper.outerIndexPtr();
  const int* Ai = upper.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    for (int p = Ap[j]; p < Ap[j + 1]; ++p) {
      if (Ai[p] > j) {
        fail("entry (" + std::to_string(Ai[p]) + ", " + std::to_string(j) +
             ") is below the diagonal; give the upper triangle only");
      }
    }
  }
}

void SparseLdl::analyze(const SparseMatrix& upper, std::span<const int> signs,
                        LdlOrdering ordering) {
  check_input(upper, signs);
  const int n = static_cast<int>(upper.rows());
  // --- Fill-reducing ordering, once. Eigen's orderings return the permutation whose
  // indices()[k] is the original index eliminated k-th (SimplicialLDLT calls it Pinv).
  perm_.resize(n);
  if (ordering == LdlOrdering::Amd && n > 0) {
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd_perm;
    Eigen::AMDOrdering<int> amd;
    amd(upper.selfadjointView<Eigen::Upper>(), amd_perm);
    for (int k = 0; k < n; ++k) perm_[k] = amd_perm.indices()[k];
  } else {
    for (int k = 0; k < n; ++k) perm_[k] = k;
  }
  analyze_ordered(upper, signs);
}

void SparseLdl::analyze(const SparseMatrix& upper, std::span<const int> signs,
                        std::span<const int> order) {
  check_input(upper, signs);
  const int n = static_cast<int>(upper.rows());
  if (static_cast<int>(order.size()) != n) {
    fail("order has " + std::to_string(order.size()) + " entries, matrix has " + std::to_string(n) +
         " rows");
  }
  std::vector<char> seen(n, 0);
  for (int k = 0; k < n; ++k) {
    const int i = order[k];
    if (i < 0 || i >= n || seen[i]) {
      fail("order[" + std::to_string(k) + "] = " + std::to_string(i) +
           " is out of range or repeated; order must be a permutation of 0.." +
           std::to_string(n - 1));
    }
    seen[i] = 1;
  }
  perm_.assign(order.begin(), order.end());
  analyze_ordered(upper, signs);
}

void SparseLdl::analyze_ordered(const SparseMatrix& upper, std::span<const int> signs) {
  const int n = static_cast<int>(upper.rows());
  const int* Ap = upper.outerIndexPtr();
  const int* Ai = upper.innerIndexPtr();
  const int nnz = Ap[n];

  n_ = n;
  factored_ = false;
  regularized_pivots_ = 0;
  iperm_.resize(n);
  for (int k = 0; k < n; ++k) iperm_[perm_[k]] = k;
  signs_.resize(n);
  for (int k = 0; k < n; ++k) signs_[k] = static_cast<int8_t>(signs[perm_[k]]);

  // --- Permuted upper triangle C = PKPᵀ and the map from input value slots into it, so a
  // value update is a scatter (O(nnz), no allocation) instead of a re-permutation.
  std::vector<std::tuple<int, int, int>> entries;  // (column, row, input slot) in C
  entries.reserve(nnz);
  for (int j = 0; j < n; ++j) {
    for (int p = Ap[j]; p < Ap[j + 1]; ++p) {
      const int a = iperm_[Ai[p]];
      const int b = iperm_[j];
      entries.emplace_back(std::max(a, b), std::min(a, b), p);
    }
  }
  std::sort(entries.begin(), entries.end());
  Cp_.assign(n + 1, 0);
  Ci_.resize(nnz);
  Cx_.assign(nnz, 0.0);
  slot_map_.resize(nnz);
  for (int s = 0; s < nnz; ++s) {
    const auto [col, row, p] = entries[s];
    ++Cp_[col + 1];
    Ci_[s] = row;
    slot_map_[p] = s;
  }
  for (int j = 0; j < n; ++j) Cp_[j + 1] += Cp_[j];

  // --- Elimination tree and counts (Liu): the nonzeros of row k of L are the nodes met
  // walking up the tree from each i with C(i,k) ≠ 0 until a node already marked for k.
  // The parent of i is the first row k > i in which L(k,i) ≠ 0.
  std::vector<int> parent(n, -1), flag(n, -1), col_count(n, 0), row_count(n, 0);
  for (int k = 0; k < n; ++k) {
    flag[k] = k;
    for (int p = Cp_[k]; p < Cp_[k + 1]; ++p) {
      for (int i = Ci_[p]; flag[i] != k; i = parent[i]) {
        if (parent[i] == -1) parent[i] = k;
        ++col_count[i];
        ++row_count[k];
        flag[i] = k;
      }
    }
  }
  Lp_.assign(n + 1, 0);
  Rp_.assign(n + 1, 0);
  for (int j = 0; j < n; ++j) {
    Lp_[j + 1] = Lp_[j] + col_count[j];
    Rp_[j + 1] = Rp_[j] + row_count[j];
  }
  const int nnz_L = Lp_[n];
  Li_.resize(nnz_L);
  Lx_.assign(nnz_L, 0.0);
  row_.resize(nnz_L);

  // --- Row patterns of L, ascending: any j < i with L(i,j) ≠ 0 is then eliminated before i,
  // which is all the up-looking solve needs. Columns fill in increasing row order.
  std::fill(flag.begin(), flag.end(), -1);
  std::vector<int> next(Lp_.begin(), Lp_.end() - 1);
  std::vector<int> row(n);
  for (int k = 0; k < n; ++k) {
    flag[k] = k;
    int len = 0;
    for (int p = Cp_[k]; p < Cp_[k + 1]; ++p) {
      for (int i = Ci_[p]; flag[i] != k; i = parent[i]) {
        row[len++] = i;
        flag[i] = k;
      }
    }
    std::sort(row.begin(), row.begin() + len);
    for (int t = 0; t < len; ++t) {
      const int i = row[t];
      const int slot = next[i]++;
      Li_[slot] = k;
      row_[Rp_[k] + t] = RowEntry{i, Lp_[i], slot};
    }
  }

  D_.assign(n, 0.0);
  Dinv_.assign(n, 0.0);
  y_.assign(n, 0.0);
  work_.assign(n, 0.0);
}

bool SparseLdl::set_values(std::span<const double> values) noexcept {
  if (values.size() != slot_map_.size()) return false;
  const std::size_t nnz = values.size();
  for (std::size_t p = 0; p < nnz; ++p) Cx_[slot_map_[p]] = values[p];
  return true;
}

bool SparseLdl::factor(const DynamicRegularization& reg) noexcept {
  factored_ = false;
  regularized_pivots_ = 0;
  const int* Cp = Cp_.data();
  const int* Ci = Ci_.data();
  const double* Cx = Cx_.data();
  const int* Li = Li_.data();
  double* Lx = Lx_.data();
  const int* Rp = Rp_.data();
  const RowEntry* row = row_.data();
  const double* Dinv = Dinv_.data();
  double* y = y_.data();

  for (int k = 0; k < n_; ++k) {
    // Row k of L from the unit-lower solve L₁₁ y = C(0:k, k); the pivot is the Schur
    // complement d = C(k,k) − Σ L(k,i) D(i) L(k,i).
    // Duplicate entries add up (+=), as in a CSC matrix that was not summed.
    double d = 0.0;
    for (int p = Cp[k]; p < Cp[k + 1]; ++p) {
      if (Ci[p] == k) {
        d += Cx[p];
      } else {
        y[Ci[p]] += Cx[p];
      }
    }
    double scale = std::abs(d);  // Σ of the magnitudes whose difference d is
    for (int t = Rp[k]; t < Rp[k + 1]; ++t) {
      const RowEntry e = row[t];
      const double yi = y[e.col];
      y[e.col] = 0.0;
      for (int p = e.begin; p < e.slot; ++p) y[Li[p]] -= Lx[p] * yi;
      const double l_ki = yi * Dinv[e.col];
      const double term = l_ki * yi;
      d -= term;
      scale += std::abs(term);
      Lx[e.slot] = l_ki;
    }
    const double sign = signs_[k];
    if (reg.enabled && sign * d <= reg.eps) {
      d = sign * std::max(reg.delta, reg.relative_delta * scale);
      ++regularized_pivots_;
    }
    if (d == 0.0 || !std::isfinite(d)) return false;  // y is all zero again here
    D_[k] = d;
    Dinv_[k] = 1.0 / d;
  }
  factored_ = true;
  return true;
}

void SparseLdl::solve(Eigen::Ref<Eigen::VectorXd> x) noexcept {
  const int n = n_;
  const int* Lp = Lp_.data();
  const int* Li = Li_.data();
  const double* Lx = Lx_.data();
  double* w = work_.data();
  for (int k = 0; k < n; ++k) w[k] = x[perm_[k]];
  for (int i = 0; i < n; ++i) {  // L w = b, column by column
    const double wi = w[i];
    for (int p = Lp[i]; p < Lp[i + 1]; ++p) w[Li[p]] -= Lx[p] * wi;
  }
  for (int i = 0; i < n; ++i) w[i] *= Dinv_[i];
  for (int i = n - 1; i >= 0; --i) {  // Lᵀ w = D⁻¹ L⁻¹ b, row of Lᵀ = column of L
    // A dot product: four partial sums so consecutive multiply-adds do not wait on each
    // other's latency (the gather itself is cheap, the columns are short).
    double s0 = w[i], s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int p = Lp[i];
    const int end = Lp[i + 1];
    for (; p + 3 < end; p += 4) {
      s0 -= Lx[p] * w[Li[p]];
      s1 -= Lx[p + 1] * w[Li[p + 1]];
      s2 -= Lx[p + 2] * w[Li[p + 2]];
      s3 -= Lx[p + 3] * w[Li[p + 3]];
    }
    for (; p < end; ++p) s0 -= Lx[p] * w[Li[p]];
    w[i] = (s0 + s1) + (s2 + s3);
  }
  for (int k = 0; k < n; ++k) x[perm_[k]] = w[k];
}

}  // namespace hoclbf::conic::detail
