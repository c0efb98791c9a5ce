#include "cones.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hoclbf::conic::detail {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// t² − ‖u‖² computed as (t − ‖u‖)(t + ‖u‖) to keep accuracy near the boundary.
template <int Dim = 0>
double soc_residual(const double* v, int d) noexcept {
  const int dd = soc_dim(SocDim<Dim>{}, d);
  double nu = 0.0;
  for (int i = 1; i < dd; ++i) nu += v[i] * v[i];
  nu = std::sqrt(nu);
  return (v[0] - nu) * (v[0] + nu);
}

// Largest α ≥ 0 with v + α dv in the SOC, v strictly interior: the smallest positive root of
// (v₀+αd₀)² − ‖v₁+αd₁‖² (the line leaves the cone through its boundary first).
template <int Dim>
double soc_step(const double* v, const double* dv, int d) noexcept {
  const int dd = soc_dim(SocDim<Dim>{}, d);
  double a = dv[0] * dv[0], b = v[0] * dv[0];
  for (int i = 1; i < dd; ++i) {
    a -= dv[i] * dv[i];
    b -= v[i] * dv[i];
  }
  b *= 2.0;
  const double c = soc_residual<Dim>(v, d);
  double alpha = kInf;
  if (dv[0] < 0.0) alpha = -v[0] / dv[0];
  if (c <= 0.0) return 0.0;
  const double disc = b * b - 4.0 * a * c;
  if (a == 0.0) {
    if (b < 0.0) alpha = std::min(alpha, -c / b);
    return alpha;
  }
  if (disc < 0.0) return alpha;  // no real root: the whole ray stays where it started
  const double sq = std::sqrt(disc);
  const double qq = -0.5 * (b + (b >= 0.0 ? sq : -sq));
  const double r1 = qq / a;
  const double r2 = qq != 0.0 ? c / qq : kInf;
  if (r1 > 0.0) alpha = std::min(alpha, r1);
  if (r2 > 0.0) alpha = std::min(alpha, r2);
  return alpha;
}

// u ∘ v = (uᵀv, u₀v₁ + v₀u₁) on one SOC block.
inline void soc_jordan_prod(int d, const double* ub, const double* vb, double* ob) noexcept {
  dispatch_soc_dim(d, [&](auto D) {
    const int dd = soc_dim(D, d);
    double dot = 0.0;
    for (int i = 0; i < dd; ++i) dot += ub[i] * vb[i];
    for (int i = 1; i < dd; ++i) ob[i] = ub[0] * vb[i] + vb[0] * ub[i];
    ob[0] = dot;
  });
}

// λ \ v on one SOC block, Arw(λ) x = v: x₀ = (λ₀v₀ − λ₁ᵀv₁)/(λᵀJλ), x₁ = (v₁ − x₀λ₁)/λ₀.
inline void soc_jordan_div(int d, const double* lb, const double* vb, double* ob) noexcept {
  dispatch_soc_dim(d, [&](auto D) {
    const int dd = soc_dim(D, d);
    double l1v = 0.0;
    for (int i = 1; i < dd; ++i) l1v += lb[i] * vb[i];
    const double rho = soc_residual<decltype(D)::value>(lb, d);
    const double x0 = (lb[0] * vb[0] - l1v) / rho;
    for (int i = 1; i < dd; ++i) ob[i] = (vb[i] - x0 * lb[i]) / lb[0];
    ob[0] = x0;
  });
}

// min(alpha, min over dv_i < 0 of v_i / (−dv_i)) on an orthant block, v strictly positive.
// Branch-free: rows with dv_i ≥ 0 divide the (strictly positive) v_i by +0 and give +∞ (a
// data-dependent branch mispredicts on about half of the rows). The divisions, the loop's cost,
// run as their own loop so that it vectorises; the minimum is then taken over four lanes (a
// minimum does not depend on the order it is taken in, and four chains of comparisons are a
// quarter as long as one).
double orthant_step(const double* __restrict v, const double* __restrict dv, int len,
                    double alpha) noexcept {
  constexpr int kChunk = 64;
  double ratio[kChunk];
  double lane[4] = {alpha, alpha, alpha, alpha};
  for (int b = 0; b < len; b += kChunk) {
    const int c = std::min(kChunk, len - b);
    for (int i = 0; i < c; ++i) ratio[i] = v[b + i] / std::max(0.0, -dv[b + i]);
    int i = 0;
    for (; i + 4 <= c; i += 4)
      for (int l = 0; l < 4; ++l) lane[l] = ratio[i + l] < lane[l] ? ratio[i + l] : lane[l];
    for (; i < c; ++i) lane[0] = ratio[i] < lane[0] ? ratio[i] : lane[0];
  }
  const double m01 = lane[1] < lane[0] ? lane[1] : lane[0];
  const double m23 = lane[3] < lane[2] ? lane[3] : lane[2];
  return m23 < m01 ? m23 : m01;
}

// orthant_step of (v, dv) and of (u, du) in one pass: two independent division chains per
// chunk, the minimum taken over both in the same four lanes (each select ignores a NaN ratio,
// as orthant_step's do, so the result is min(orthant_step(v), orthant_step(u)) bit for bit).
double orthant_step2(const double* __restrict v, const double* __restrict dv,
                     const double* __restrict u, const double* __restrict du, int len,
                     double alpha) noexcept {
  constexpr int kChunk = 64;
  double ratio_v[kChunk], ratio_u[kChunk];
  double lane[4] = {alpha, alpha, alpha, alpha};
  for (int b = 0; b < len; b += kChunk) {
    const int c = std::min(kChunk, len - b);
    for (int i = 0; i < c; ++i) {
      ratio_v[i] = v[b + i] / std::max(0.0, -dv[b + i]);
      ratio_u[i] = u[b + i] / std::max(0.0, -du[b + i]);
    }
    int i = 0;
    for (; i + 4 <= c; i += 4)
      for (int l = 0; l < 4; ++l) {
        lane[l] = ratio_v[i + l] < lane[l] ? ratio_v[i + l] : lane[l];
        lane[l] = ratio_u[i + l] < lane[l] ? ratio_u[i + l] : lane[l];
      }
    for (; i < c; ++i) {
      lane[0] = ratio_v[i] < lane[0] ? ratio_v[i] : lane[0];
      lane[0] = ratio_u[i] < lane[0] ? ratio_u[i] : lane[0];
    }
  }
  const double m01 = lane[1] < lane[0] ? lane[1] : lane[0];
  const double m23 = lane[3] < lane[2] ? lane[3] : lane[2];
  return m23 < m01 ? m23 : m01;
}

// NT scaling of an orthant block: W = √(s/z), λ = W z = √(sz); two divisions per row. Its own
// function with every pointer restrict, so that it vectorises: inlined into update_scaling's
// cone loop, GCC 12 does not vectorise it ("no vectype" for the loads), and as scalar code its
// divisions and square roots dominate update_scaling.
void orthant_scaling(int d, const double* __restrict s, const double* __restrict z,
                     double* __restrict hh, double* __restrict ww, double* __restrict li_inv,
                     double* __restrict wi_inv) noexcept {
  for (int i = 0; i < d; ++i) {
    const double h = s[i] * (1.0 / z[i]);
    const double wi = std::sqrt(h);
    const double li = wi * z[i];
    const double linv = 1.0 / li;
    hh[i] = h;
    ww[i] = wi;
    li_inv[i] = linv;
    wi_inv[i] = z[i] * linv;
  }
}
}  // namespace

void ConeWork::resize(const ConeLayout& layout) {
  w_nonneg.assign(layout.m, 0.0);
  h_nonneg.assign(layout.m, 0.0);
  winv_nonneg.assign(layout.m, 0.0);
  lambda_inv.assign(layout.m, 0.0);
  eta.assign(layout.num_soc, 1.0);
  eta_inv.assign(layout.num_soc, 1.0);
  eta2.assign(layout.num_soc, 1.0);
  soc_w.assign(layout.soc_w_size, 0.0);
  soc_inv_1pw0.assign(layout.num_soc, 0.5);
  soc_H.assign(layout.soc_dense_size, 0.0);
  lambda.assign(layout.m, 0.0);
  tmp.assign(layout.m, 0.0);
}

ConeScaling ConeWork::view() const noexcept {
  return {h_nonneg, eta2, soc_w, soc_H};
}

void ConeWork::set_identity(const ConeLayout& layout) noexcept {
  for (std::size_t c = 0; c < layout.cones.size(); ++c) {
    if (layout.cones[c].type != ConeType::Nonnegative) continue;
    for (int i = 0; i < layout.cones[c].dim; ++i) {
      w_nonneg[layout.offsets[c] + i] = 1.0;
      winv_nonneg[layout.offsets[c] + i] = 1.0;
      h_nonneg[layout.offsets[c] + i] = 1.0;
    }
  }
  for (int k = 0; k < layout.num_soc; ++k) {
    const int d = layout.soc_dim[k];
    eta[k] = eta2[k] = eta_inv[k] = 1.0;
    soc_inv_1pw0[k] = 0.5;
    double* w = soc_w.data() + layout.soc_w_offset[k];
    double* H = soc_H.data() + layout.soc_dense_offset[k];
    for (int i = 0; i < d; ++i) w[i] = i == 0 ? 1.0 : 0.0;
    for (int i = 0; i < d * d; ++i) H[i] = 0.0;
    for (int i = 0; i < d; ++i) H[i * d + i] = 1.0;
  }
}

ConeLayout make_cone_layout(const std::vector<Cone>& cones) {
  ConeLayout L;
  L.cones = cones;
  int off = 0;
  for (const Cone& c : cones) {
    L.offsets.push_back(off);
    if (c.type == ConeType::Zero) L.num_zero_rows += c.dim;
    if (c.type == ConeType::Nonnegative) L.num_nonneg_rows += c.dim;
    if (c.type == ConeType::SecondOrder) {
      L.soc_row.push_back(off);
      L.soc_dim.push_back(c.dim);
      L.soc_w_offset.push_back(L.soc_w_size);
      L.soc_dense_offset.push_back(L.soc_dense_size);
      L.soc_w_size += c.dim;
      L.soc_dense_size += c.dim * c.dim;
      ++L.num_soc;
    }
    off += c.dim;
  }
  L.m = off;
  return L;
}

int cone_degree(const ConeLayout& layout) noexcept {
  return layout.num_nonneg_rows + layout.num_soc;
}

bool update_scaling(const ConeLayout& L, const double* s, const double* z, ConeWork& w) noexcept {
  int k = 0;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        for (int i = off; i < off + d; ++i) w.lambda[i] = 0.0;
        break;
      case ConeType::Nonnegative: {
        // Interiority first, as one branch-free reduction, so that the scaling loop below has no
        // exit and vectorises.
        bool interior = true;
        for (int i = off; i < off + d; ++i) interior &= (s[i] > 0.0) & (z[i] > 0.0);
        if (!interior) return false;
        orthant_scaling(d, s + off, z + off, w.h_nonneg.data() + off, w.w_nonneg.data() + off,
                        w.lambda_inv.data() + off, w.winv_nonneg.data() + off);
        break;
      }
      case ConeType::SecondOrder: {
        // Nesterov–Todd point (docs/conic.md §Scaling): s̄ = s/√(sᵀJs), z̄ = z/√(zᵀJz),
        // γ = √((1 + s̄ᵀz̄)/2), w̄ = (s̄ + Jz̄)/(2γ), η = (sᵀJs / zᵀJz)^¼.
        const bool ok = dispatch_soc_dim(d, [&](auto D) {
          constexpr int Dim = decltype(D)::value;
          const int dd = soc_dim(D, d);
          const double* sb = s + off;
          const double* zb = z + off;
          const double sres = soc_residual<Dim>(sb, d), zres = soc_residual<Dim>(zb, d);
          if (!(sres > 0.0) || !(zres > 0.0) || !(sb[0] > 0.0) || !(zb[0] > 0.0)) return false;
          const double ss = 1.0 / std::sqrt(sres), zs = 1.0 / std::sqrt(zres);
          double dot = 0.0;
          for (int i = 0; i < dd; ++i) dot += sb[i] * zb[i];
          dot *= ss * zs;
          const double gamma = std::sqrt(0.5 * (1.0 + dot));
          double* wb = w.soc_w.data() + L.soc_w_offset[k];
          const double inv2g = 0.5 / gamma;
          wb[0] = inv2g * (ss * sb[0] + zs * zb[0]);
          for (int i = 1; i < dd; ++i) wb[i] = inv2g * (ss * sb[i] - zs * zb[i]);
          // Renormalise so that w̄ᵀJw̄ = 1 exactly: w̄₀ = √(1 + ‖w̄₁‖²).
          double n1 = 0.0;
          for (int i = 1; i < dd; ++i) n1 += wb[i] * wb[i];
          wb[0] = std::sqrt(1.0 + n1);
          w.soc_inv_1pw0[k] = 1.0 / (1.0 + wb[0]);
          const double eta = std::sqrt(std::sqrt(sres / zres));
          w.eta[k] = eta;
          w.eta_inv[k] = 1.0 / eta;
          w.eta2[k] = eta * eta;
          double* H = w.soc_H.data() + L.soc_dense_offset[k];
          for (int cc = 0; cc < dd; ++cc)
            for (int r = 0; r < dd; ++r) {
              double v = 2.0 * wb[r] * wb[cc];
              if (r == cc) v += (r == 0 ? -1.0 : 1.0);
              H[cc * dd + r] = w.eta2[k] * v;
            }
          return true;
        });
        if (!ok) return false;
        ++k;
        break;
      }
    }
  }
  // λ = W z (orthant rows: √(sz), already consistent with lambda_inv).
  mul_W(L, w, z, w.lambda.data());
  return true;
}

void mul_W(const ConeLayout& L, const ConeWork& w, const double* v, double* out) noexcept {
  int k = 0;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        for (int i = off; i < off + d; ++i) out[i] = 0.0;
        break;
      case ConeType::Nonnegative:
        for (int i = off; i < off + d; ++i) out[i] = w.w_nonneg[i] * v[i];
        break;
      case ConeType::SecondOrder: {
        soc_mul_W(w.soc_w.data() + L.soc_w_offset[k], w.eta[k], w.soc_inv_1pw0[k], d, v + off,
                  out + off);
        ++k;
        break;
      }
    }
  }
}

void mul_Winv(const ConeLayout& L, const ConeWork& w, const double* v, double* out) noexcept {
  int k = 0;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        for (int i = off; i < off + d; ++i) out[i] = 0.0;
        break;
      case ConeType::Nonnegative:
        for (int i = off; i < off + d; ++i) out[i] = v[i] * w.winv_nonneg[i];
        break;
      case ConeType::SecondOrder: {
        soc_mul_Winv(w.soc_w.data() + L.soc_w_offset[k], w.eta_inv[k], w.soc_inv_1pw0[k], d,
                     v + off, out + off);
        ++k;
        break;
      }
    }
  }
}

double quad_H(const ConeLayout& L, const ConeWork& w, const double* v) noexcept {
  double acc = 0.0;
  int k = 0;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    if (L.cones[c].type == ConeType::Nonnegative) {
      for (int i = off; i < off + d; ++i) acc += w.h_nonneg[i] * v[i] * v[i];
    } else if (L.cones[c].type == ConeType::SecondOrder) {
      // vᵀHv = ‖W v‖² (cancellation-free, see soc_mul_W).
      const double* wb = w.soc_w.data() + L.soc_w_offset[k];
      const double* vb = v + off;
      acc += dispatch_soc_dim(d, [&](auto D) {
        const int dd = soc_dim(D, d);
        double w1v = 0.0;
        for (int i = 1; i < dd; ++i) w1v += wb[i] * vb[i];
        const double coef = vb[0] + w1v * w.soc_inv_1pw0[k];
        double acc2 = (wb[0] * vb[0] + w1v) * (wb[0] * vb[0] + w1v);
        for (int i = 1; i < dd; ++i) acc2 += (vb[i] + coef * wb[i]) * (vb[i] + coef * wb[i]);
        return w.eta2[k] * acc2;
      });
      ++k;
    }
  }
  return acc;
}

void neg_sum_H(const ConeLayout& L, const ConeWork& w, const double* u, const double* v,
               double* out) noexcept {
  int k = 0;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        for (int i = off; i < off + d; ++i) out[i] = -u[i] - 0.0;
        break;
      case ConeType::Nonnegative:
        for (int i = off; i < off + d; ++i) out[i] = -u[i] - (0.0 + w.h_nonneg[i] * v[i]);
        break;
      case ConeType::SecondOrder: {
        const double* wb = w.soc_w.data() + L.soc_w_offset[k];
        double* t = w.tmp.data() + off;
        dispatch_soc_dim(d, [&](auto D) {
          const int dd = soc_dim(D, d);
          soc_mul_H(wb, w.eta[k], w.soc_inv_1pw0[k], dd, v + off, t);
          for (int i = 0; i < dd; ++i) out[off + i] = -u[off + i] - (0.0 + t[i]);
        });
        ++k;
        break;
      }
    }
  }
}

void jordan_prod(const ConeLayout& L, const double* u, const double* v, double* out) noexcept {
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        for (int i = off; i < off + d; ++i) out[i] = 0.0;
        break;
      case ConeType::Nonnegative:
        for (int i = off; i < off + d; ++i) out[i] = u[i] * v[i];
        break;
      case ConeType::SecondOrder:
        soc_jordan_prod(d, u + off, v + off, out + off);
        break;
    }
  }
}

void jordan_div(const ConeLayout& L, const ConeWork& w, const double* v, double* out) noexcept {
  const double* lambda = w.lambda.data();
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        for (int i = off; i < off + d; ++i) out[i] = 0.0;
        break;
      case ConeType::Nonnegative:
        for (int i = off; i < off + d; ++i) out[i] = v[i] * w.lambda_inv[i];
        break;
      case ConeType::SecondOrder:
        soc_jordan_div(d, lambda + off, v + off, out + off);
        break;
    }
  }
}

void corrector_rhs(const ConeLayout& L, const ConeWork& w, const double* ds_a, const double* dz_a,
                   double shift, double eta_res, const double* rz, double* d_s, double* t1,
                   double* t2, double* t3, double* rhs_z) noexcept {
  int k = 0;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        // W, W⁻¹ and the Jordan operations are 0 on zero rows; add_identity skips them.
        for (int i = off; i < off + d; ++i) {
          d_s[i] += 0.0;
          t2[i] = 0.0;
          rhs_z[i] = -eta_res * rz[i] + t2[i];
        }
        break;
      case ConeType::Nonnegative: {
        const double* __restrict wi = w.winv_nonneg.data();
        const double* __restrict ww = w.w_nonneg.data();
        const double* __restrict li = w.lambda_inv.data();
        for (int i = off; i < off + d; ++i) {
          const double a = ds_a[i] * wi[i];
          const double b = ww[i] * dz_a[i];
          double v = d_s[i] + a * b;
          v += shift;
          d_s[i] = v;
          t2[i] = ww[i] * (v * li[i]);
          rhs_z[i] = -eta_res * rz[i] + t2[i];
        }
        break;
      }
      case ConeType::SecondOrder: {
        const double* wb = w.soc_w.data() + L.soc_w_offset[k];
        soc_mul_Winv(wb, w.eta_inv[k], w.soc_inv_1pw0[k], d, ds_a + off, t1 + off);
        soc_mul_W(wb, w.eta[k], w.soc_inv_1pw0[k], d, dz_a + off, t2 + off);
        soc_jordan_prod(d, t1 + off, t2 + off, t3 + off);
        for (int i = off; i < off + d; ++i) d_s[i] += t3[i];
        d_s[off] += shift;
        soc_jordan_div(d, w.lambda.data() + off, d_s + off, t1 + off);
        soc_mul_W(wb, w.eta[k], w.soc_inv_1pw0[k], d, t1 + off, t2 + off);
        for (int i = off; i < off + d; ++i) rhs_z[i] = -eta_res * rz[i] + t2[i];
        ++k;
        break;
      }
    }
  }
}

void add_identity(const ConeLayout& L, double a, double* out) noexcept {
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    if (L.cones[c].type == ConeType::Nonnegative) {
      for (int i = off; i < off + d; ++i) out[i] += a;
    } else if (L.cones[c].type == ConeType::SecondOrder) {
      out[off] += a;
    }
  }
}

double step_length_cone(const ConeLayout& L, const double* v, const double* dv,
                        double alpha_max) noexcept {
  double alpha = alpha_max;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    if (L.cones[c].type == ConeType::Nonnegative) {
      alpha = orthant_step(v + off, dv + off, d, alpha);
    } else if (L.cones[c].type == ConeType::SecondOrder) {
      const double a = dispatch_soc_dim(
          d, [&](auto D) { return soc_step<decltype(D)::value>(v + off, dv + off, d); });
      alpha = std::min(alpha, a);
    }
  }
  return std::max(alpha, 0.0);
}

double step_length_pair(const ConeLayout& L, const double* s, const double* ds, const double* z,
                        const double* dz, double alpha_max) noexcept {
  double alpha = alpha_max;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    if (L.cones[c].type == ConeType::Nonnegative) {
      alpha = orthant_step2(s + off, ds + off, z + off, dz + off, d, alpha);
    } else if (L.cones[c].type == ConeType::SecondOrder) {
      dispatch_soc_dim(d, [&](auto D) {
        const double a_s = soc_step<decltype(D)::value>(s + off, ds + off, d);
        const double a_z = soc_step<decltype(D)::value>(z + off, dz + off, d);
        alpha = std::min(alpha, a_s);
        alpha = std::min(alpha, a_z);
      });
    }
  }
  return std::max(alpha, 0.0);
}

// Clarabel's _shift_to_cone_interior (docs/conic.md §Initial point): one common shift of every
// block by a multiple of e, large enough that the worst block gets margin
// target = max(1, 0.1·Σ positive margins / ν); a vector already inside with that margin is left
// alone. One common shift, rather than a shift of every block by +1 regardless, keeps
// well-placed blocks at the least-squares point, which saves iterations.
void shift_to_cone(const ConeLayout& L, double* v, bool zero_rows_to_zero) noexcept {
  double min_margin = kInf, pos_margin = 0.0;
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    switch (L.cones[c].type) {
      case ConeType::Zero:
        if (zero_rows_to_zero)
          for (int i = off; i < off + d; ++i) v[i] = 0.0;
        break;
      case ConeType::Nonnegative:
        for (int i = off; i < off + d; ++i) {
          min_margin = std::min(min_margin, v[i]);
          pos_margin += std::max(0.0, v[i]);
        }
        break;
      case ConeType::SecondOrder: {
        double nu = 0.0;
        for (int i = off + 1; i < off + d; ++i) nu += v[i] * v[i];
        const double margin = v[off] - std::sqrt(nu);
        min_margin = std::min(min_margin, margin);
        pos_margin += std::max(0.0, margin);
        break;
      }
    }
  }
  const int degree = cone_degree(L);
  if (degree == 0) return;  // zero cones only: nothing to shift
  const double target = std::max(1.0, 0.1 * pos_margin / degree);
  if (min_margin <= 0.0) {
    // Two separate shifts: adding −min_margin + target at once can round a large outside
    // component to exactly 0 (or −0).
    add_identity(L, -min_margin, v);
    add_identity(L, target, v);
  } else if (min_margin < target) {
    add_identity(L, target - min_margin, v);
  }
}

}  // namespace hoclbf::conic::detail
