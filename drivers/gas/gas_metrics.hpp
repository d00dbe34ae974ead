// Metrics of the shock / boundary-layer interaction of the Daru–Tenaud problem (G2, G3), along the
// no-slip wall y = lo of a 2D box whose wall x = hi reflects the shock.
//
// Reflected shock. Per row, the leading shock front x_f(y) is the first x (scanning from a quarter
// of the box towards the right) where the normalised pressure jump over two cells,
// (p_{i+1} − p_{i−1}) / (p_{i+1} + p_{i−1}), exceeds `jump` (default 0.05: a captured shock has
// 0.2–0.5 there, the smooth flow < 0.01), refined linearly between the bracketing nodes.
// reflected_shock_x is the median of x_f over the upper half of the box, where the shock is a
// nearly straight, nearly vertical line x = a1 + b1 y (least-squares fit over that half).
// Triple point. Near the wall the reflected shock bifurcates into a lambda whose forward leg runs
// obliquely ahead to the wall. The leg's rows are those whose front lies more than `leg_offset` left
// of the upper line; a second line x = a2 + b2 y is fitted to them (rows below `wall_band`, where the
// leg bends into the boundary layer, left out), and the triple point is where the two lines meet.
// Without a leg (fewer than four such rows) it is reported as NaN.
// Primary vortex. The large clockwise vortex right of the reflected shock: its centre is the
// minimum of the vorticity ω = ∂v/∂x − ∂u/∂y in x ∈ [x_s, lo + 0.95 L], y ∈ [lo + wall_band,
// lo + H/2] (the walls' own vorticity layers left out); its extent is the region ω < 0 connected to
// the centre (4-connected, within that window), and its height the top of that region — the ω = 0
// line above the core, interpolated between nodes. These definitions are made here (Daru & Tenaud
// read the vortex off density contours); docs/gas.md puts the numbers beside the published ones.
// Both bands are lengths, not cell counts (defaults 0.02 L and 0.012 L; 5 and 3 cells at 250×125):
// with three cells, as before, the 1000×500 runs took the wall's own shear layer, 3 mm thick, for the
// vortex core and curved rows of the upper shock for the leg
// (GasMetrics.ShockBoundaryLayerMetricsDoNotDependOnTheMesh checks the extraction on a synthetic
// field on the three meshes).
#pragma once
#include "engine/mesh.hpp"

#include <array>

namespace pmf::drivers::gas {

struct WallInteraction {
    double vortex_height = 0;              ///< top of the primary vortex's separated region
    std::array<double, 2> vortex_centre{}; ///< minimum of ω
    std::array<double, 2> triple_point{};  ///< lambda-shock triple point
    double reflected_shock_x = 0;          ///< reflected shock far from the wall
};

struct WallMetricsOptions {
    double jump = 0.05;        ///< normalised pressure jump over two cells that marks the shock front
    double wall_band = 0.02;   ///< × L: rows nearer the wall than this are left out (leg fit, vortex window)
    double leg_offset = 0.012; ///< × L: a row belongs to the leg if its front is this far left of the upper line
};

/// w: primitives (u, v, p, θ) with filled ghosts (the vorticity takes centred differences).
WallInteraction shock_boundary_layer_metrics(const Grid<2>& g, const MeshView<2>& w, const WallMetricsOptions& opt = {});

} // namespace pmf::drivers::gas
