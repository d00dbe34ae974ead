// Level-set helpers on uniform vertex-centred meshes: smoothed Heaviside and delta, curvature,
// closest-point redistancing, and the measures of the phase {φ < 0} (2D).
//
//   H_ε(d) = 0 (d < −ε),  ½(1 + d/ε + sin(πd/ε)/π) (|d| ≤ ε),  1 (d > ε);   δ_ε = H_ε'
//            (the cosine smoothing of Peskin / Sussman, Smereka & Osher 1994: ∫δ_ε = 1, even).
//   κ = ∇·(∇φ/|∇φ|) = (|∇φ|² Δφ − ∇φᵀ (∇∇φ) ∇φ) / |∇φ|³   by centred differences of order 2 or 4
//            (mixed derivatives as tensor products of the first-derivative stencil), capped at
//            ±kappa_max (the medial axis of a distance function has |∇φ| → 0 and κ → ∞).
//
// Redistancing by closest points (after Chopp 2001, SIAM J. Sci. Comput. 23): φ is interpolated by
// a stencil of kernels/stencil.hpp (Λ4,2 by default: C², 4th order; continued across walls as
// the even image), and for every node x with |φ|/|∇φ| < newton_band·h the closest point y of the
// zero level of the interpolant is found by Newton's method on the optimality system of
// min ½|y − x|² subject to φ(y) = 0, i.e. y − x + λ∇φ(y) = 0, φ(y) = 0 (exact Hessian of the
// interpolant, steps limited to one cell), from y₀ = x − φ∇φ/|∇φ|² (the node's own projection),
// then from every cut cell that can hold the closest point (a start that comes back to the foot
// already found stops; near a medial axis several stationary points are nearly equidistant, and
// which cut cell is "nearest" among equidistant ones is a tie broken by scan order: a single start
// broke mirror symmetry), keeping the smallest distance; then φ(x) ← sign(φ(x)) |x − y|.
// With preserve_area (2D), each component k of {φ < 0} gets φ ← φ + δ_k on the nodes whose
// closest point lies on it, δ_k = (A_k(new) − A_k(old))/P_k (Newton passes): the closest points of
// the Λ4,2 interpolant widen features thinner than a few cells (its undershoot at the kinks of a
// distance function), which repeated redistancing would turn into a growth of thin skirts.
// Farther nodes keep their value, clipped at ±band·h: φ is a signed distance near the
// interface, clipped at ±band·h. The zero level is where the
// interpolant vanishes, before and after: the interface does not move (to the interpolation
// error), unlike the PDE reinitialisation φ_τ + S(φ)(|∇φ| − 1) = 0, which displaces it by O(h^p)
// per pseudo-time and loses area. Where Newton fails (no convergence in max_iterations, or a
// closest point farther than its nearest cut cell allows) the node takes the distance to the
// centre of its nearest cut cell, an upper bound within half a cell diagonal (counted in the
// report; beyond the band, where both are clipped, it is not a failure).
//
// Phase measures (2D): each cell is split into four triangles through its centre (φ and the
// field there: the mean of the corners, which keeps the mirror symmetries of the mesh); φ and f
// are linear on a triangle, so its part where φ < 0 is a polygon whose area, first moments, ∫f
// and boundary length (the φ = 0 segment) are exact: area and centroid converge at 2nd order,
// the perimeter of a smooth contour at 2nd order. Components are the 4-connected sets of nodes
// with φ < 0; a cell's contribution goes to the component of its first inside corner.
#pragma once
#include "engine/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string_view>
#include <vector>

namespace pmf::kernels {

inline double smoothed_heaviside(double d, double eps) {
    if (d <= -eps) return 0;
    if (d >= eps) return 1;
    // clamped: near d = ±ε the sum rounds up to ~1e-16 outside [0, 1] (ρ of B2 at ε = 2h fell
    // 6e-14 below ρ_in), and ρ, μ from H must stay within the phase values
    return std::clamp(0.5 * (1 + d / eps + std::sin(std::numbers::pi * d / eps) / std::numbers::pi), 0.0, 1.0);
}
inline double smoothed_delta(double d, double eps) {
    if (d <= -eps || d >= eps) return 0;
    return 0.5 / eps * (1 + std::cos(std::numbers::pi * d / eps));
}

/// out[co] = κ(φ) on the interior nodes where |φ| < band (0 elsewhere); phi needs order/2 filled
/// ghost layers.
template <int D>
void curvature(const Grid<D>& g, const MeshView<D>& phi, int c, const MeshView<D>& out, int co, int order, double kappa_max,
               double band = 1e300);

/// Extension along the normals: for every node with |φ| < band, out[co] = f at the point
/// x − φ∇φ/|∇φ|² (the closest point of the zero level when φ is a distance), both φ's gradient
/// and f interpolated by `stencil`; other nodes get f itself. phi and f need filled ghosts.
template <int D>
void extend_along_normals(std::string_view stencil, const Grid<D>& g, const MeshView<D>& phi, int c, const MeshView<D>& f,
                          int cf, double band, const MeshView<D>& out, int co);

/// Biharmonic filter of component c (in place, interior nodes):
///   φ ← φ − s/(16D²) (L²φ − m),   Lφ_i = Σ_d (φ_{i+e_d} − 2φ_i + φ_{i−e_d})   (index units).
/// L's symbol is −4 Σ_d sin²(k_d h/2): strength s ∈ [0, 1] multiplies the highest mode (−1, −1, …)ⁱ
/// by 1 − s (s = 1 removes it), the 2h mode of one axis by 1 − s/D², a smooth mode by
/// 1 − O(s (kh)⁴). On a signed distance L²φ = h⁴Δ²φ + O(h⁶) (Δ²r = 1/r³ in 2D), isotropic to
/// leading order: with m = 0 a circle stays a circle and moves out by s h⁴/(64 R³) per call (2D).
/// With interface_eps > 0 (a length), m is the δ_ε-weighted mean of L²φ over the interface, so the
/// zero level does not move on average (area-neutral; one m for all components). Why bubbles needs
/// it: docs/bubbles.md (the surface-tension coupling has a grid-scale mode nothing else damps).
/// `work`: 2 components with ≥ 1 ghost layer (Lφ, L²φ); phi needs ≥ 1 ghost layer.
template <int D>
void biharmonic_filter(const MeshView<D>& phi, int c, const std::type_identity_t<GhostRules<D>>& rules, double strength,
                       double interface_eps, const MeshView<D>& work);

struct RedistanceOptions {
    std::string_view stencil = "lambda42"; ///< interpolant of φ (kernels/stencil.hpp names)
    double band = 8;                       ///< φ is clipped at ± band cells
    double newton_band = 64;               ///< closest points for |φ|/|∇φ| < min(this, band) cells; farther
                                           ///< nodes keep |φ| clamped into [newton_band, band] cells
    int max_iterations = 24;               ///< Newton steps per start (was 50; B2 at 1/64: 99.8 % of the
                                           ///< converged starts take ≤ 20, and no node falls back)
    double tolerance = 1e-10;              ///< Newton stop: |step| < tolerance·h
    bool preserve_area = false;            ///< 2D: restore the area of each component of {φ < 0}
};

struct RedistanceReport {
    std::size_t band_nodes = 0; ///< nodes whose closest point was computed
    std::size_t fallback = 0;   ///< of those, nodes where Newton failed (kept the seed distance)
    double max_change = 0;      ///< max |φ_new − φ_old| over nodes with |φ_old| < 2h (interface cells)
    double area_change = 0;     ///< Σ_k |A_k(new) − A_k(old)| / Σ_k A_k(old) before the area correction
    double max_shift = 0;       ///< largest |δ_k| of the area correction (in units of h)
};

/// Redistances component c of phi in place (interior nodes); fills its ghosts with `rules` first,
/// so phi needs the stencil's reach + 1 ghost layers.
template <int D>
RedistanceReport redistance(const Grid<D>& g, const MeshView<D>& phi, int c, const std::type_identity_t<GhostRules<D>>& rules,
                            const RedistanceOptions& options = {});

/// φ and ∇φ of the stencil interpolant at x (phi with filled ghosts; x inside the domain).
template <int D>
double interpolate(std::string_view stencil, const Grid<D>& g, const MeshView<D>& phi, int c,
                   const std::type_identity_t<std::array<double, D>>& x, std::array<double, D>* gradient = nullptr);

/// Integrals over the phase {φ < 0} (2D).
struct PhaseMeasures {
    double area = 0, perimeter = 0;
    double x = 0, y = 0; ///< first moments ∫x, ∫y
    double f = 0;        ///< ∫ of the field passed to measure_phase (0 without one)
};

/// Restores the area of the phase {φ < 0} (2D) to `target` by one uniform shift, φ ← φ − δ on the
/// interior nodes (a global volume correction of the level set; Sussman & Puckett 2000 use the
/// same constraint). δ solves A(φ − δ) = target, A the piecewise-linear area of measure_phase:
/// Newton with the slope dA/dδ = perimeter (exact when |∇φ| = 1), then secant steps, until
/// |A − target| ≤ 1e-12 target (at most 8 passes). Returns δ (a length; > 0 grows the phase) and
/// the area found before the shift. A uniform shift keeps every symmetry of φ and moves each
/// component by the same distance.
struct PhaseAreaShift {
    double delta = 0;       ///< the shift
    double area_before = 0; ///< A(φ) on entry
};
PhaseAreaShift restore_phase_area(const Grid<2>& g, const MeshView<2>& phi, int c, double target);

/// Restores the area of each component k of {φ < 0} (label_phase's numbering) to targets[k] by a
/// shift φ ← φ − δ_k on the nodes of its region: its own nodes, and the outside nodes up to
/// `layers` 4-connected steps away that are nearer to it than to any other component (layer by
/// layer from the components; a node first reached from two components at once belongs to none
/// and keeps its value, so mirror-symmetric φ gives mirror-symmetric regions). Newton on each
/// A_k(δ) with slope P_k, then secant steps, as restore_phase_area, until every |A_k − target_k|
/// ≤ 1e-12 target_k (at most 16 passes). Where the component count is not targets.size() (a
/// merger, a break-up) before or after the shift, a component has no perimeter, or the passes end
/// farther than 1e-9 from a target, φ is left as it came and `applied` is false. Targets are in label_phase's order (scan order of each component's
/// first node): the caller keeps them in that order. The per-bubble form of the volume
/// correction: one uniform shift moves area between bubbles whose transport errors differ.
struct ComponentAreaShift {
    bool applied = false;
    double max_delta = 0;            ///< max_k |δ_k| (a length)
    std::vector<double> area_before; ///< A_k(φ) on entry
};
ComponentAreaShift restore_component_areas(const Grid<2>& g, const MeshView<2>& phi, int c,
                                           const std::vector<double>& targets, int layers = 8);

/// Labels the 4-connected components of {φ < 0}: label[node] = 0, 1, … (scan order of their first
/// node), −1 outside; returns the number of components.
int label_phase(const Grid<2>& g, const MeshView<2>& phi, int c, std::vector<int>& label);

/// Totals over {φ < 0}, and per component when `label` (from label_phase) is given.
PhaseMeasures measure_phase(const Grid<2>& g, const MeshView<2>& phi, int c, const MeshView<2>* field, int cf,
                            const std::vector<int>* label = nullptr, int components = 0,
                            std::vector<PhaseMeasures>* per_component = nullptr);

} // namespace pmf::kernels
