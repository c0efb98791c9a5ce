// Cone operations of the interior-point method (docs/conic.md §Scaling): Nesterov–Todd scaling,
// Jordan products, step-to-boundary and the interior shift of the initial point. Free functions
// over the fixed ConeLayout, allocation-free; zero-cone rows have s = 0, z free, H = 0.
//
//   ConeWork w;  w.resize(layout);
//   update_scaling(layout, s, z, w);          // W, H = WᵀW, λ = W z
//   const double a = step_length(layout, s, ds, z, dz);
#pragma once

#include <vector>

#include "kkt.hpp"
#include "soc_dim.hpp"

namespace hoclbf::conic::detail {

/// out = W v for one SOC block: W = η [w̄₀ w̄₁ᵀ; w̄₁ I + w̄₁w̄₁ᵀ/(1+w̄₀)], with the block's
/// constant inv_1pw0 = 1/(1 + w̄₀) hoisted out (ConeWork::soc_inv_1pw0). Products with H = W²
/// must go through W twice: the dense η²(2w̄w̄ᵀ − J) loses the small eigenvalue to cancellation
/// when w̄₀ is large (iterates near the cone boundary). out may equal v.
inline void soc_mul_W(const double* w, double eta, double inv_1pw0, int d, const double* v,
                      double* out) noexcept {
  dispatch_soc_dim(d, [&](auto D) {
    const int dd = soc_dim(D, d);
    double w1v = 0.0;
    for (int i = 1; i < dd; ++i) w1v += w[i] * v[i];
    const double coef = v[0] + w1v * inv_1pw0;
    const double o0 = eta * (w[0] * v[0] + w1v);
    for (int i = 1; i < dd; ++i) out[i] = eta * (v[i] + coef * w[i]);
    out[0] = o0;
  });
}

/// out = H v = W (W v) for one SOC block (two products, not the dense H: see soc_mul_W).
inline void soc_mul_H(const double* w, double eta, double inv_1pw0, int d, const double* v,
                      double* out) noexcept {
  soc_mul_W(w, eta, inv_1pw0, d, v, out);
  soc_mul_W(w, eta, inv_1pw0, d, out, out);
}

/// out = W⁻¹ v for one SOC block: W⁻¹ = η⁻¹ [w̄₀ −w̄₁ᵀ; −w̄₁ I + w̄₁w̄₁ᵀ/(1+w̄₀)]. out may equal v.
inline void soc_mul_Winv(const double* w, double inv_eta, double inv_1pw0, int d, const double* v,
                         double* out) noexcept {
  dispatch_soc_dim(d, [&](auto D) {
    const int dd = soc_dim(D, d);
    double w1v = 0.0;
    for (int i = 1; i < dd; ++i) w1v += w[i] * v[i];
    const double coef = -v[0] + w1v * inv_1pw0;
    const double o0 = inv_eta * (w[0] * v[0] - w1v);
    for (int i = 1; i < dd; ++i) out[i] = inv_eta * (v[i] + coef * w[i]);
    out[0] = o0;
  });
}

/// Scaling state for the current iterate.
struct ConeWork {
  std::vector<double> w_nonneg;      ///< length m: W_ii = √(s_i / z_i) on Nonnegative rows
  std::vector<double> h_nonneg;      ///< length m: H_ii = s_i / z_i
  std::vector<double> winv_nonneg;   ///< length m: 1 / W_ii
  std::vector<double> lambda_inv;    ///< length m: 1 / λ_i on Nonnegative rows
  std::vector<double> eta;           ///< per SOC: η
  std::vector<double> eta_inv;       ///< per SOC: 1/η
  std::vector<double> eta2;          ///< per SOC: η²
  std::vector<double> soc_w;         ///< per SOC block: w̄ (w̄ᵀJw̄ = 1)
  std::vector<double> soc_inv_1pw0;  ///< per SOC: 1/(1 + w̄₀), the one division of W and W⁻¹
  std::vector<double> soc_H;         ///< per SOC block: dense H = η²(2w̄w̄ᵀ − J)
  std::vector<double> lambda;        ///< length m: λ = W z = W⁻ᵀ s (0 on zero rows)
  mutable std::vector<double> tmp;   ///< length m workspace for H products
  void resize(const ConeLayout& layout);
  ConeScaling view() const noexcept;
  /// W = I (H = I) on every Nonnegative/SOC block: the initial-point system of Clarabel.
  void set_identity(const ConeLayout& layout) noexcept;
};

/// The row layout of a product of cones (offsets, SOC blocks and their workspace offsets).
ConeLayout make_cone_layout(const std::vector<Cone>& cones);

/// Degree ν of K (zero cone excluded): #Nonnegative rows + #SOC blocks.
int cone_degree(const ConeLayout& layout) noexcept;

/// NT scaling of (s, z); returns false when (s, z) is not strictly interior.
bool update_scaling(const ConeLayout& layout, const double* s, const double* z,
                    ConeWork& w) noexcept;

/// out = W v, out = W⁻¹ v (W symmetric), blockwise; 0 on zero rows. out may equal v.
void mul_W(const ConeLayout& layout, const ConeWork& w, const double* v, double* out) noexcept;
void mul_Winv(const ConeLayout& layout, const ConeWork& w, const double* v, double* out) noexcept;
/// vᵀ H v (H = WᵀW).
double quad_H(const ConeLayout& layout, const ConeWork& w, const double* v) noexcept;
/// out = −u − (0 + H v) blockwise, in one pass (the IPM's Δs = −W(λ \ d_s) − HΔz; H = 0 on
/// zero rows, out = −u − 0 there).
void neg_sum_H(const ConeLayout& layout, const ConeWork& w, const double* u, const double* v,
               double* out) noexcept;

/// Jordan product out = u ∘ v and inverse product out = λ \ v (λ ∘ out = v); 0 on zero rows.
void jordan_prod(const ConeLayout& layout, const double* u, const double* v, double* out) noexcept;
void jordan_div(const ConeLayout& layout, const ConeWork& w, const double* v, double* out) noexcept;
/// The corrector's cone part in one pass over the blocks (docs/conic.md §Newton step):
/// d_s ← d_s + (W⁻¹Δs_a)∘(WΔz_a) + shift·e, t2 = W(λ \ d_s), rhs_z = −eta_res·r_z + t2. The same
/// operations in the same order as mul_Winv, mul_W, jordan_prod, the sum, add_identity,
/// jordan_div, mul_W and the right-hand-side loop one after another (bitwise the same answers);
/// t1, t3 are length-m workspace.
void corrector_rhs(const ConeLayout& layout, const ConeWork& w, const double* ds_a,
                   const double* dz_a, double shift, double eta_res, const double* rz, double* d_s,
                   double* t1, double* t2, double* t3, double* rhs_z) noexcept;
/// out += a·e (e the cone identity: 1 on Nonnegative rows, (1, 0…) per SOC).
void add_identity(const ConeLayout& layout, double a, double* out) noexcept;

/// Largest α ≤ alpha_max with v + α dv in K (zero rows skipped). The IPM calls the fused
/// step_length_pair and corrector_rhs below; this, mul_Winv and jordan_div are the one-operation
/// forms they are tested against bit for bit (tests/conic/test_conic_kernels.cpp).
double step_length_cone(const ConeLayout& layout, const double* v, const double* dv,
                        double alpha_max) noexcept;

/// min(step_length_cone(s, ds), step_length_cone(z, dz)) with α ≤ alpha_max, bit for bit, in one
/// pass: the division and square-root chains of s and z overlap (a minimum, and the NaN ratios
/// it ignores, do not depend on the order the candidates come in). Every candidate is ≥ 0 for
/// strictly interior s, z, and a negative one is clamped to 0 in both forms.
double step_length_pair(const ConeLayout& layout, const double* s, const double* ds,
                        const double* z, const double* dz, double alpha_max) noexcept;

/// Shift v into the interior (Clarabel's rule, docs/conic.md §Initial point): one common shift
/// v += a·e so that the worst block margin (min_i v_i on an orthant, t − ‖u‖ on an SOC) becomes
/// max(1, 0.1·Σ positive margins / ν); a v already inside with that margin is left alone.
/// Zero rows set to 0 when zero_rows_to_zero.
void shift_to_cone(const ConeLayout& layout, double* v, bool zero_rows_to_zero) noexcept;

}  // namespace hoclbf::conic::detail
