// Interpolation / remeshing stencils as types (DESIGN.md §2.4), weights from ../shared/KERNELS.md.
//
// Convention (HySoP): a particle at grid coordinate t = (x - lo)/h has cell j = floor(t + o) with
// o = 1/2 for centred (odd-support) stencils and 0 otherwise, and offset y = t - j (y ∈ [0,1) or
// [-1/2, 1/2)). Weight w_k(y), k = 0..support-1, goes to node j - shift + k. Each w_k is a polynomial
// in y stored highest degree first over a common denominator and evaluated by Horner's rule.
//
//   stencil    support shift  moments kept  interpolating  regularity   reference
//   cic          2      0       0,1          yes            C0          linear (cloud in cell)
//   m3           3      1       0,1          no             C1          quadratic B-spline (centred)
//   lambda2      3      1       0,1,2        yes            discont.    Λ2, quadratic Lagrange (centred)
//   mp4          4      1       0,1,2        yes            C1          M'4 = Λ2,1 (Monaghan 1985)
//   lambda42     6      2       0..4         yes            C2          Λ4,2 (Cottet et al. 2014)
//   lambda64     8      3       0..6         yes            C4          Λ6,4
//   lambda84    10      4       0..8         yes            C4          Λ8,4
// Moments: Σ_k w_k(y) (k - shift - y)^m = δ_{m0} (centred stencils: the same with y measured from j).
#pragma once
#include "engine/config.hpp"

#include <algorithm>
#include <array>
#include <concepts>
#include <string_view>

namespace pmf::kernels {

template <class S>
concept Stencil = requires {
    { S::name } -> std::convertible_to<std::string_view>;
    { S::support } -> std::convertible_to<int>;
    { S::shift } -> std::convertible_to<int>;
    { S::centred } -> std::convertible_to<bool>;
    { S::moments } -> std::convertible_to<int>;
    { S::interpolating } -> std::convertible_to<bool>;
} && requires(double y, double* w) { S::weights(y, w); };

/// Polynomial stencil from a coefficient table; T is a scalar or an xsimd batch.
template <int Support, int Degree>
struct PolyStencil {
    static constexpr int support = Support;
    static constexpr int degree = Degree;
    using Table = std::array<std::array<double, Degree + 1>, Support>;

    /// Horner's rule on the coefficients over the denominator (one FMA per degree: the division is
    /// folded into the table, at most an ulp per coefficient, where a final scaling cost one more
    /// multiplication per weight). Taking one weight as 1 minus the others saves Degree more but
    /// was measured slower on the split sweeps (its chain of additions): not done.
    template <class T>
    static inline void eval(const Table& C, double denom, T y, T* w) {
        for (int k = 0; k < Support; ++k) {
            T acc(C[k][0] / denom);
            for (int p = 1; p <= Degree; ++p) acc = acc * y + T(C[k][p] / denom);
            w[k] = acc;
        }
    }
    /// dw_k/dy, for gradients of interpolated fields.
    template <class T>
    static inline void eval_derivative(const Table& C, double denom, T y, T* w) {
        const T scale(1.0 / denom);
        for (int k = 0; k < Support; ++k) {
            T acc(Degree * C[k][0]);
            for (int p = 1; p < Degree; ++p) acc = acc * y + T((Degree - p) * C[k][p]);
            w[k] = acc * scale;
        }
    }
};

/// The table, its properties and the derivative weights; weights() is PMF_STENCIL_BODY's Horner
/// evaluation unless the stencil gives a cheaper form of the same polynomials.
#define PMF_STENCIL_TABLE(NAME, SUPPORT, DEGREE, SHIFT, CENTRED, MOMENTS, INTERP, DENOM, ...)                 \
    static constexpr std::string_view name = NAME;                                                           \
    static constexpr int shift = SHIFT;                                                                      \
    static constexpr bool centred = CENTRED;                                                                 \
    static constexpr int moments = MOMENTS;                                                                  \
    static constexpr bool interpolating = INTERP;                                                            \
    static constexpr double denominator = DENOM;                                                             \
    static constexpr Table coefficients = {{__VA_ARGS__}};                                                   \
    template <class T>                                                                                       \
    static inline void derivative_weights(T y, T* w) {                                                       \
        eval_derivative<T>(coefficients, DENOM, y, w);                                                       \
    }

#define PMF_STENCIL_BODY(NAME, SUPPORT, DEGREE, SHIFT, CENTRED, MOMENTS, INTERP, DENOM, ...)                  \
    PMF_STENCIL_TABLE(NAME, SUPPORT, DEGREE, SHIFT, CENTRED, MOMENTS, INTERP, DENOM, __VA_ARGS__)            \
    template <class T>                                                                                       \
    static inline void weights(T y, T* w) {                                                                  \
        eval<T>(coefficients, DENOM, y, w);                                                                  \
    }

struct Cic : PolyStencil<2, 1> {
    PMF_STENCIL_BODY("cic", 2, 1, 0, false, 2, true, 1.0, {{-1, 1}}, {{1, 0}})
};

struct M3 : PolyStencil<3, 2> {
    // ½(y−½)², ¾ − y², ½(y+½)² with y ∈ [-½, ½) (×8 over 8)
    PMF_STENCIL_BODY("m3", 3, 2, 1, true, 2, false, 8.0, {{4, -4, 1}}, {{-8, 0, 6}}, {{4, 4, 1}})
};

struct Lambda2 : PolyStencil<3, 2> {
    // y(y−1)/2, 1 − y², y(y+1)/2 with y ∈ [-½, ½)
    PMF_STENCIL_BODY("lambda2", 3, 2, 1, true, 3, true, 2.0, {{1, -1, 0}}, {{-2, 0, 2}}, {{1, 1, 0}})
};

struct MPrime4 : PolyStencil<4, 3> {
    PMF_STENCIL_TABLE("mp4", 4, 3, 1, false, 3, true, 2.0, {{-1, 2, -1, 0}}, {{3, -5, 0, 2}}, {{-3, 4, 1, 0}},
                     {{1, -1, 0, 0}})
    /// The same polynomials in factored form, g = 1 − y:
    ///   w0 = −½ y g²,  w1 = 1 + y² (3/2 y − 5/2),  w3 = −½ y² g,  w2 = 1 − w0 − w1 − w3,
    /// 7 multiplications / FMAs and 4 additions where Horner's rule over the table takes 16 and
    /// none; the kernels evaluate it for every particle and axis, and it is exact at the nodes
    /// (y = 0: w = (0, 1, 0, 0)) and a partition of unity by construction.
    template <class T>
    static inline void weights(T y, T* w) {
        const T g = T(1.0) - y, h = T(-0.5) * (y * g), y2 = y * y;
        w[0] = h * g;
        w[3] = h * y;
        w[1] = y2 * (T(1.5) * y - T(2.5)) + T(1.0);
        w[2] = (T(1.0) - w[1]) - (w[0] + w[3]);
    }
    /// q · w_k(y) in the same form (9 multiplications / FMAs where weights() and the products take
    /// 11): the P2M column sweep's y-weights times the particle value.
    template <class T>
    static inline void weights_scaled(T y, T q, T* w) {
        const T g = T(1.0) - y, h = (T(-0.5) * q) * (y * g), y2 = y * y;
        w[0] = h * g;
        w[3] = h * y;
        w[1] = (y2 * q) * (T(1.5) * y - T(2.5)) + q;
        w[2] = (q - w[1]) - (w[0] + w[3]);
    }
};

struct Lambda42 : PolyStencil<6, 5> {
    PMF_STENCIL_BODY("lambda42", 6, 5, 2, false, 5, true, 24.0, {{-5, 13, -9, -1, 2, 0}},
                     {{25, -64, 39, 16, -16, 0}}, {{-50, 126, -70, -30, 0, 24}}, {{50, -124, 66, 16, 16, 0}},
                     {{-25, 61, -33, -1, -2, 0}}, {{5, -12, 7, 0, 0, 0}})
};

struct Lambda64 : PolyStencil<8, 9> {
    PMF_STENCIL_BODY("lambda64", 8, 9, 3, false, 7, true, 720.0,
                     {{290, -1305, 2231, -1718, 500, -5, 15, 4, -12, 0}},
                     {{-2030, 9135, -15617, 12027, -3509, 60, -120, -54, 108, 0}},
                     {{6090, -27405, 46851, -36084, 10548, -195, 195, 540, -540, 0}},
                     {{-10150, 45675, -78085, 60145, -17605, 280, 0, -980, 0, 720}},
                     {{10150, -45675, 78085, -60150, 17620, -195, -195, 540, 540, 0}},
                     {{-6090, 27405, -46851, 36093, -10575, 60, 120, -54, -108, 0}},
                     {{2030, -9135, 15617, -12032, 3524, -5, -15, 4, 12, 0}},
                     {{-290, 1305, -2231, 1719, -503, 0, 0, 0, 0, 0}})
};

struct Lambda84 : PolyStencil<10, 9> {
    PMF_STENCIL_BODY("lambda84", 10, 9, 4, false, 9, true, 40320.0,
                     {{-3569, 16061, -27454, 21126, -6125, 49, -196, -36, 144, 0}},
                     {{32121, -144548, 247074, -190092, 55125, -672, 2016, 512, -1536, 0}},
                     {{-128484, 578188, -988256, 760312, -221060, 4732, -9464, -4032, 8064, 0}},
                     {{299796, -1349096, 2305856, -1774136, 517580, -13664, 13664, 32256, -32256, 0}},
                     {{-449694, 2023630, -3458700, 2661540, -778806, 19110, 0, -57400, 0, 40320}},
                     {{449694, -2023616, 3458644, -2662016, 780430, -13664, -13664, 32256, 32256, 0}},
                     {{-299796, 1349068, -2305744, 1775032, -520660, 4732, 9464, -4032, -8064, 0}},
                     {{128484, -578168, 988176, -760872, 223020, -672, -2016, 512, 1536, 0}},
                     {{-32121, 144541, -247046, 190246, -55685, 49, 196, -36, -144, 0}},
                     {{3569, -16060, 27450, -21140, 6181, 0, 0, 0, 0, 0}})
};

#undef PMF_STENCIL_BODY

/// Nodes a stencil reaches left and right of its cell: ghosts a P2M target needs (+1 for x = hi).
template <Stencil S>
inline constexpr int reach = S::shift > S::support - 1 - S::shift ? S::shift : S::support - 1 - S::shift;

template <Stencil S>
inline constexpr double cell_offset = S::centred ? 0.5 : 0.0;

/// Mesh nodes a particle's footprint covers in D dimensions: support^D.
template <Stencil S, int D>
inline constexpr int stencil_nodes = D == 1 ? S::support : D == 2 ? S::support * S::support : S::support * S::support * S::support;

/// Limited (non-oscillatory) Λ2 of Magni & Cottet 2012 as implemented in SCALES (KERNELS.md §3):
/// M3 plus a limited anti-diffusive flux on each interface,
///   w_{-1} = ½(y−½)² − L₋,  w_0 = ¾ − y² + L₋ + L₊,  w_{+1} = ½(y+½)² − L₊,
/// with L∓ = φ∓/8 the limiter of the particle's left/right interface; φ = 1 everywhere gives Λ2,
/// φ = 0 gives M3. Mass is conserved for any limiter values. Two limiters:
///   "lambda2_limited"  limiter(): SCALES' van Leer limiter (KERNELS.md §3);
///   "lambda2_tvd"      limiter_tvd(): the largest φ that Harten's lemma proves TVD, capped by a
///                      second-order target (derivation at limiter_tvd).
struct LimitedLambda2 {
    static constexpr std::string_view name = "lambda2_limited";
    static constexpr std::string_view tvd_name = "lambda2_tvd";
    static constexpr int support = 3, shift = 1;
    static constexpr bool centred = true;
    template <class T>
    static inline void weights(T y, T lm, T lp, T* w) {
        const T h(0.5);
        w[0] = h * (y - h) * (y - h) - lm;
        w[2] = h * (y + h) * (y + h) - lp;
        w[1] = T(1) - (w[0] + w[2]);
    }
    /// Van Leer limiter value L = φ/8 of an interface with slope `ds` and upwind slope `ds_up`, for
    /// a particle of fractional displacement afl = t − nint(t):
    ///   r = max(0, ds_up/ds), φ/8 = ½ min(0.9, (|afl| + ½)²) · r/(1 + r)   (0 where ds = 0).
    static inline double limiter(double ds, double ds_up, double afl) {
        if (ds == 0) return 0;
        double r = ds_up / ds;
        r = r > 0 ? r : 0;
        const double a = (afl < 0 ? -afl : afl) + 0.5;
        const double c = a * a < 0.9 ? a * a : 0.9;
        return 0.5 * c * r / (1 + r);
    }
    /// Limiter L = φ/8 of "lambda2_tvd". With every particle at the same offset y (|y| ≤ ½, flow
    /// towards +, upwind slope Δ_{i−½}, r = Δ_{i−½}/Δ_{i+½}) the sweep updates node i as
    ///   q_i' = q_i + (c − L_{i+½}) Δ_{i+½} − (a − L_{i−½}) Δ_{i−½},   a = ½(½+|y|)², c = ½(½−|y|)²
    /// (a, c: the M3 weights thrown downstream and upstream). Harten's lemma (q' = q + C Δ₊ − D Δ₋,
    /// C, D ≥ 0, C + D ≤ 1 ⇒ TVD) holds with L ≤ c for any data and, moving the part of L above c
    /// to the upwind difference through r, with L ≤ min(a, c + (¾ − y²) r) where r > 0. This limiter
    /// takes L = max(c, ψ(r)/8), ψ = min(1, 2r) (ψ = 0 at extrema), inside that bound for every y
    /// (r/4 ≤ (¾ − y²) r and 1/8 ≤ a): Λ2 (second order) where the profile is monotone and smooth,
    /// and never less than c, so at small |y| the sweep is near the identity whatever the data
    /// (c → 1/8 as y → 0). SCALES' limiter instead takes φ = 2 min(0.9, (|y|+½)²) ψ_vL(r): ½ at
    /// y = 0 on a smooth profile, i.e. (1 − φ)/4 = h²/8 of variance added per sweep however small
    /// the displacement. Larger targets (ψ = 1 up to the bound, superbee) were measured and ripple
    /// (docs/gas.md).
    static inline double limiter_tvd(double ds, double ds_up, double afl) {
        const double y = afl < 0 ? -afl : afl;
        const double c = 0.5 * (0.5 - y) * (0.5 - y);
        if (ds == 0) return c; // L multiplies Δ = 0 in the update: any admissible value
        const double r = ds_up / ds;
        return r > 0 ? std::max(c, std::min(1.0, 2 * r) / 8) : c;
    }
};

} // namespace pmf::kernels
