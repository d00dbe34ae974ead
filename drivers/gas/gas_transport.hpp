// Transport of the PIC method: the particles (one per node after the previous remeshing) move
// with their own velocity and are remeshed, one axis at a time (directional splitting,
// kernels/remesh_split.hpp). Between sources the motion is pressureless, u_t + u·∇u = 0, so a
// particle's velocity is constant and its displacement over τ is exactly τ u_a (no integrator
// error): δ_i = τ m_a/(ρ h_a) cells at every node, the same for ρ, ρu and E.
//
// Boundaries by images, not by folding: each line is copied into an extended line with G image
// nodes per side — mirror images with the component's parity (and the displacement's, odd at a
// wall) or zero-gradient copies at an outflow — remeshed as a periodic line and copied back. The
// images deposit what the mirror-symmetric (or constant-extended) particle set would, including
// the doubled contribution to the wall node itself that a plain fold of the ghost deposits misses
// (fold_line adds ghost m to node −m; the wall node's image is itself), so the trapezoid-weighted
// totals are exactly conserved in a closed box and particles enter / leave through outflow sides.
// Junk from the periodic wrap lands in the images only (G ≥ reach + 2 + max|δ|).
//
// Limiters: the limited kernel limits ρ, ρu and E each with its own limiter, pulled towards the
// smallest of the three by numerics.limiter_coupling = κ (kernels::SweepArgs::limiter_coupling).
// Own limiters change u = ρu/ρ and p where only ρ jumps: on Sod at 100 cells the contact's start-up
// leaves ripples on both plateaus (total variation +2.9 %); shared ones (κ = 1) keep u and p across
// a contact but clip ρ wherever ρu or E has an extremum (the rarefaction: L1 1.32× the TVD
// solver's). κ = ½ is in between (docs/gas.md).
// Positivity: with own limiters near vacuum the limited kernel can return E < |ρu|²/2ρ. A flagged
// segment whose limited result has ρ ≤ 0 or p ≤ 0 anywhere is remeshed with M3 instead (quadratic B-spline: positive weights shared by every component, so ρ > 0
// and, by Jensen's inequality on |m|²/ρ, E − |m|²/2ρ > 0 are kept); the count is reported.
// Kernels: "mp4" (M'4, the tuned sweep), a limited Λ2 (scalar line routine: "lambda2_tvd", the
// TVD-maximal limiter of kernels/stencil.hpp, or "lambda2_limited", SCALES' van Leer limiter of
// KERNELS.md §3) or "hybrid": both sweeps on the whole field, then on each line the nodes
// flagged by a shock/contact sensor (widened by `width` nodes) take the limited result and the
// others the M'4 one; each flagged segment's mass mismatch with M'4 (the difference of the two
// kernels' fluxes through its ends, ≈ 0 where the ends sit in quiet flow) is taken back from its
// nodes in proportion to |L − M|, so the blend conserves exactly what M'4 conserves. (Putting it on
// the segment's end nodes instead makes a spike there when an end is not quiet; the spike is
// flagged next step and the segment runs away at a node per step.) (Remeshing χq and (1 − χ)q separately
// is conservative too but wrong: the limiter sees a jump at the mask edge and diffuses across it.)
// Sensors (per axis, max over the axes and over f = ρ and f = p; flagged where ψ > threshold):
//   jameson  ψ_i = |f_{i+1} − 2f_i + f_{i−1}| / (f_{i+1} + 2f_i + f_{i−1})      (relative amplitude: strong jumps)
//   ratio    ψ_i = |f_{i+1} − 2f_i + f_{i−1}| / (|f_{i+1} − f_i| + |f_i − f_{i−1}| + 0.002 f_i)
//            (smoothness: ≈ 1 at jumps, kinks and extrema whatever their size, ≈ h|f''|/2|f'| where
//            smooth; it keeps flagging a contact after it has spread over several cells)
// and, for either, where |u_a(i+1) − u_a(i−1)| > 2 · velocity_threshold · c along some axis a (strong
// compressions and expansions with uniform ρ and p, e.g. the 123 problem's initial velocity jump).
#pragma once
#include "drivers/gas/gas_state.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace pmf::drivers::gas {

enum class RemeshKernel { mp4, limited, hybrid };
RemeshKernel parse_remesh_kernel(std::string_view s); ///< "mp4", "lambda2_limited", "lambda2_tvd", "hybrid"
enum class Sensor { jameson, ratio };
Sensor parse_sensor(std::string_view s); ///< "jameson", "ratio"

template <int D>
class Transport {
  public:
    Transport() = default;
    /// `limited`: the limited kernel of "limited" and "hybrid" ("lambda2_tvd" or "lambda2_limited").
    Transport(const Grid<D>& g, const Boundaries<D>& b, RemeshKernel k, std::string_view limited, Sensor sensor,
              double threshold, double velocity_threshold, int width, double limiter_coupling, double gamma);

    /// Flags the nodes to remesh with the limited kernel (hybrid only); u and w with 1+ ghosts.
    void update_sensor(const MeshView<D>& u, const MeshView<D>& w);
    /// Moves every node's particle by τ u_axis along `axis` and remeshes it (u: the state).
    void sweep(const MeshView<D>& u, int axis, double tau);
    /// Fraction of the nodes flagged by the last update_sensor (0 unless hybrid).
    double flagged_fraction() const { return m_flagged; }
    /// The sensor flags (1 limited, 0 M'4) on the grid, no ghosts.
    MeshView<D> flags() { return m_chi.view(); }
    RemeshKernel kernel() const { return m_kernel; }
    /// Flagged segments remeshed with M3 because the limited result had ρ ≤ 0 or p ≤ 0 (run total).
    long fallbacks() const { return m_fallbacks; }
    void set_fallbacks(long n) { m_fallbacks = n; }
    /// Largest |δ| (cells) of the last sweep.
    double last_max_displacement() const { return m_last_dmax; }

  private:
    void to_extended(const MeshView<D>& q, int comps, const AxisRules<D>* rules, MeshField<D>& ext, int axis,
                     const MeshView<D>* weight, bool complement);
    void run(std::string_view stencil, MeshField<D>& q, int axis, const MeshView<D>& disp);
    void build_windows(const MeshView<D>& u, int axis, int margin);
    void pack_windows(int axis);
    void blend(const MeshView<D>& u, int axis);
    struct Segment {
        int start, len; ///< flagged nodes start .. start + len − 1 (line coordinates, may exceed n on periodic lines)
    };
    struct Window {
        std::ptrdiff_t line;
        int lo, hi;     ///< line coordinates [lo, hi) (images beyond the ends, wrapped when periodic)
        int row, col;   ///< where it starts in the compact mesh
    };

    Grid<D> m_grid{};
    Boundaries<D> m_bounds{};
    ComponentRules<D> m_rules{};
    RemeshKernel m_kernel = RemeshKernel::mp4;
    std::string m_limited = "lambda2_limited";
    Sensor m_sensor = Sensor::ratio;
    double m_threshold = 0.02, m_velocity_threshold = 0;
    int m_width = 2;
    double m_limiter_coupling = 0; ///< kernels::SweepArgs::limiter_coupling of the limited kernel
    real m_gamma = real(1.4);
    int m_pad = 8;
    double m_flagged = 0, m_last_dmax = 0;
    long m_fallbacks = 0;
    MeshField<D> m_disp, m_chi, m_tmp;
    std::array<MeshField<D>, D> m_ext_lim, m_ext_mp4, m_ext_disp;
    std::vector<Segment> m_segments;
    std::vector<Window> m_windows;
    std::vector<int> m_line_windows, m_line_segments; ///< per line: first window / segment (CSR)
    std::array<MeshField<2>, D> m_compact, m_compact_m3, m_compact_disp; ///< hybrid: flagged windows as lines
    int m_compact_rows = 0;
};

} // namespace pmf::drivers::gas
