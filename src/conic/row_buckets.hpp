// Sparse gathers out_i = init_i ⊕ Σ_p val_p · x_{idx_p} over the rows of a compressed matrix
// (CSR rows of A, or CSC columns of A = rows of Aᵀ), with the rows grouped by their length.
// The control-step programs have rows of 1 to 5 entries: a loop over each row's entries costs
// more in loop control than in arithmetic, so rows of length K ≤ kMaxBucketLength run through a
// kernel with K unrolled. Every row still accumulates its entries in storage order, starting
// from init_i: the sums are bitwise those of the plain row loop.
#pragma once

#include <array>
#include <utility>
#include <vector>

namespace hoclbf::conic::detail {

class RowBuckets {
 public:
  static constexpr int kMaxBucketLength = 6;

  /// Groups the rows of the compressed structure ptr[0..rows] by length.
  void setup(const int* ptr, int rows) {
    for (auto& b : row_) b.clear();
    for (auto& b : start_) b.clear();
    for (int r = 0; r < rows; ++r) {
      const int len = ptr[r + 1] - ptr[r];
      const int b = len <= kMaxBucketLength ? len : kMaxBucketLength + 1;
      row_[b].push_back(r);
      start_[b].push_back(ptr[r]);
      if (b == kMaxBucketLength + 1) start_[b].push_back(ptr[r + 1]);
    }
  }

  /// out[r] = fold of acc = init(r), acc = step(acc, term(p)) over the row's positions p.
  template <class Init, class Step, class Term>
  void fold(double* out, Init init, Step step, Term term) const noexcept {
    fold_fixed(std::make_integer_sequence<int, kMaxBucketLength + 1>{}, out, init, step, term);
    const std::vector<int>& rows = row_[kMaxBucketLength + 1];
    const std::vector<int>& se = start_[kMaxBucketLength + 1];
    for (std::size_t t = 0; t < rows.size(); ++t) {
      double acc = init(rows[t]);
      for (int p = se[2 * t]; p < se[2 * t + 1]; ++p) acc = step(acc, term(p));
      out[rows[t]] = acc;
    }
  }

  /// The product gather: term(p) = val[p] · x[idx[p]].
  template <class Init, class Step>
  void gather(const int* __restrict idx, const double* __restrict val, const double* __restrict x,
              double* __restrict out, Init init, Step step) const noexcept {
    fold(out, init, step, [&](int p) { return val[p] * x[idx[p]]; });
  }

  /// Two product gathers over the same rows in one sweep (a paired KKT solve): the index and
  /// value loads are shared and the two sums' chains interleave. Each output is bitwise that of
  /// its own gather().
  template <class Init1, class Init2, class Step>
  void gather2(const int* __restrict idx, const double* __restrict val, const double* __restrict x1,
               const double* __restrict x2, double* __restrict out1, double* __restrict out2,
               Init1 init1, Init2 init2, Step step) const noexcept {
    gather2_fixed(std::make_integer_sequence<int, kMaxBucketLength + 1>{}, idx, val, x1, x2, out1,
                  out2, init1, init2, step);
    const std::vector<int>& rows = row_[kMaxBucketLength + 1];
    const std::vector<int>& se = start_[kMaxBucketLength + 1];
    for (std::size_t t = 0; t < rows.size(); ++t) {
      double a1 = init1(rows[t]), a2 = init2(rows[t]);
      for (int p = se[2 * t]; p < se[2 * t + 1]; ++p) {
        a1 = step(a1, val[p] * x1[idx[p]]);
        a2 = step(a2, val[p] * x2[idx[p]]);
      }
      out1[rows[t]] = a1;
      out2[rows[t]] = a2;
    }
  }

 private:
  template <int K, class Init, class Step, class Term>
  void fold_length(double* out, Init& init, Step& step, Term& term) const noexcept {
    const std::vector<int>& rows = row_[K];
    const std::vector<int>& starts = start_[K];
    for (std::size_t t = 0; t < rows.size(); ++t) {
      const int s = starts[t];
      double acc = init(rows[t]);
#pragma GCC unroll 8
      for (int q = 0; q < K; ++q) acc = step(acc, term(s + q));
      out[rows[t]] = acc;
    }
  }
  template <int K, class Init1, class Init2, class Step>
  void gather2_length(const int* __restrict idx, const double* __restrict val,
                      const double* __restrict x1, const double* __restrict x2,
                      double* __restrict out1, double* __restrict out2, Init1& init1, Init2& init2,
                      Step& step) const noexcept {
    const std::vector<int>& rows = row_[K];
    const std::vector<int>& starts = start_[K];
    for (std::size_t t = 0; t < rows.size(); ++t) {
      const int s = starts[t];
      double a1 = init1(rows[t]), a2 = init2(rows[t]);
#pragma GCC unroll 8
      for (int q = 0; q < K; ++q) {
        const double v = val[s + q];
        const int c = idx[s + q];
        a1 = step(a1, v * x1[c]);
        a2 = step(a2, v * x2[c]);
      }
      out1[rows[t]] = a1;
      out2[rows[t]] = a2;
    }
  }
  template <int... Ks, class Init1, class Init2, class Step>
  void gather2_fixed(std::integer_sequence<int, Ks...>, const int* idx, const double* val,
                     const double* x1, const double* x2, double* out1, double* out2, Init1& init1,
                     Init2& init2, Step& step) const noexcept {
    (gather2_length<Ks>(idx, val, x1, x2, out1, out2, init1, init2, step), ...);
  }
  template <int... Ks, class Init, class Step, class Term>
  void fold_fixed(std::integer_sequence<int, Ks...>, double* out, Init& init, Step& step,
                  Term& term) const noexcept {
    (fold_length<Ks>(out, init, step, term), ...);
  }

  // Bucket K ≤ kMaxBucketLength: rows of length K and their first positions; the last bucket:
  // longer rows with [begin, end) pairs.
  std::array<std::vector<int>, kMaxBucketLength + 2> row_, start_;
};

}  // namespace hoclbf::conic::detail
