// drivers/bubbles B1 (BENCHMARKS.md, the seed's Fig. 2): two bubbles on the axis x = 1/2 rise and
// merge, at 64x128 (the scene is 128x256). What is checked is what the issue asks of B1: the area
// of each phase conserved to 1e-3 before the merger, and left-right symmetry to 1e-8 for the
// symmetric set-up. The areas hold by numerics.area_correction = "components" (a shift of φ around
// each bubble per step, restoring each bubble's area until they merge); the tests bound that shift
// too, so a scheme that drifts cannot hide behind it, and check each bubble's area, not only the
// phase's (a uniform shift held the phase to 3e-10 while moving 5.7 % of area between them). Measured
// figures beside each assertion; docs/bubbles.md has the uncorrected drift and the per-bubble areas.
#include "driver_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using pmf::test::run_scene;

namespace {

/// max over the steps before the merger (two components) of |A_k − A_k(first step)|/A_k(first
/// step), k = 1, 2: the area of each bubble (diagnostics area_1, area_2).
double bubble_area_drift(const pmf::test::RunResult& r) {
    const auto a1 = r.column("area_1"), a2 = r.column("area_2"), nc = r.column("components");
    EXPECT_TRUE(!nc.empty() && a1.size() == nc.size() && a2.size() == nc.size() && nc[0] == 2)
        << "diagnostics must have area_1, area_2 and components, two bubbles at the start";
    if (nc.empty() || a1.size() != nc.size() || a2.size() != nc.size()) return 1e300;
    double d = 0;
    for (std::size_t i = 0; i < nc.size() && nc[i] == 2; ++i)
        d = std::max({d, std::abs(a1[i] - a1[0]) / a1[0], std::abs(a2[i] - a2[0]) / a2[0]});
    return d;
}

} // namespace

TEST(BubblesMerge, SurfaceTensionAreaAndSymmetryBeforeTheMerger) {
    const auto r = run_scene("drivers/scenes/two_bubbles.toml",
                             {"mesh.cells=[64, 128]", "time.end=1.6", "output.pictures=[]", "output.fields=[]"});
    const double tm = r.metric("t_merge"), area = r.metric("max_area_drift");
    const double fix = r.metric("area_correction_max_cells"), fixsum = r.metric("area_correction_sum");
    const double asym = r.metric("max_asymmetry_before_merge"), asym_all = r.metric("max_asymmetry");
    std::printf("B1 sigma = 0.05, 64x128: t_merge %.3f, max area drift %.2e (correction: max %.4f cells/step, "
                "sum %+.2e), asymmetry before the merger %.2e, to t = 1.6 %.2e\n",
                tm, area, fix, fixsum, asym, asym_all);
    EXPECT_GT(tm, 1.0);  // they merge inside the run: measured 1.304
    EXPECT_LT(tm, 1.6);
    const double each = bubble_area_drift(r);
    std::printf("  each bubble's area before the merger within %.2e\n", each);
    EXPECT_LE(area, 1e-3);  // the bound; measured 8.8e-13
    EXPECT_LE(each, 1e-3);  // the bound, for each bubble: measured 1.0e-12 (one uniform shift: 5.7e-2)
    EXPECT_LE(fix, 0.05);   // the correction stays a small fraction of a cell per step: measured 0.039
    EXPECT_LE(asym, 1e-8);  // the bound; measured 1.1e-10 (projection to 1e-10, mirror-safe redistancing)
    EXPECT_LE(asym_all, 1e-6); // after the merger too: measured 2.2e-10
    EXPECT_GE(r.metric("density_min"), 0.02 - 1e-12); // ρ from H(φ): within the phase values
    EXPECT_LE(r.metric("density_max"), 1.0 + 1e-12);
}

TEST(BubblesMerge, WithoutSurfaceTensionTheAreaAndSymmetryHold) {
    // No surface tension: the lower bubble pierces the upper one at t ≈ 0.44 and the pair rolls
    // up. The area is held as above, and the symmetry too: the redistancing's area restoration
    // attributes each node to the bubble its closest point lies on (by its nearest cut cell
    // instead, a node halfway between the bubbles and its mirror image got different bubbles'
    // shifts: 5.4e-3 before the merger).
    const auto r = run_scene("drivers/scenes/two_bubbles_no_tension.toml",
                             {"mesh.cells=[64, 128]", "time.end=0.6", "output.pictures=[]", "output.fields=[]"});
    const double tm = r.metric("t_merge"), area = r.metric("max_area_drift"), fix = r.metric("area_correction_max_cells");
    std::printf("B1 sigma = 0, 64x128: t_merge %.3f, max area drift %.2e, correction max %.4f cells/step, "
                "asymmetry before the merger %.2e\n",
                tm, area, fix, r.metric("max_asymmetry_before_merge"));
    EXPECT_GT(tm, 0.3); // measured 0.422
    EXPECT_LT(tm, 0.6);
    const double each = bubble_area_drift(r);
    std::printf("  each bubble's area before the merger within %.2e\n", each);
    EXPECT_LE(area, 1e-3); // measured 9.9e-13
    EXPECT_LE(each, 1e-3); // each bubble: measured 8e-13
    EXPECT_LE(fix, 0.05);  // measured 0.008
    EXPECT_LE(r.metric("max_asymmetry_before_merge"), 1e-8); // the bound; measured 8.0e-11
    EXPECT_GE(r.metric("density_min"), 0.02 - 1e-12);
    EXPECT_LE(r.metric("density_max"), 1.0 + 1e-12);
}
