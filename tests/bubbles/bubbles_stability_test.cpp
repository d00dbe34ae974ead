// drivers/bubbles stability (label stability): Hysing test case 2 (B3: density ratio 1000,
// viscosity ratio 100, thin skirts) runs to t = 3 at h = 1/64 without blowing up, keeps the
// bubble area within 1 % (BENCHMARKS.md; with the scene's per-step area correction, whose total
// is bounded too), and the density never leaves the two phase values by
// more than 1 % of their difference; the three time-step limits are reported every step.
#include "driver_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using pmf::test::run_scene;

TEST(BubblesStability, HysingCase2ReachesT3BoundedWithItsArea) {
    const auto r = run_scene("drivers/scenes/hysing_case2.toml", {"mesh.cells=[64,128]", "output.pictures=[]", "output.fields=[]"});
    const auto t = r.column("time");
    ASSERT_FALSE(t.empty());
    EXPECT_NEAR(t.back(), 3.0, 1e-9) << "stopped early";
    const auto drift = r.column("area_drift");
    double worst = 0;
    for (double d : drift) worst = std::max(worst, std::abs(d));
    EXPECT_LE(worst, 0.01); // BENCHMARKS.md B3: area within 1 % (measured 1e-12: the per-step area correction)
    // ... and the scheme itself: the correction (a uniform shift of φ per step) put back 1.2 % in all
    // and moved φ by 1e-4 cells at most in a step. Without it the area drifts +1.13 % by t = 3
    // (numerics.area_correction = "none"; +0.41 % with the redistancing before the mirror-safe
    // closest points of docs/bubbles.md): the scheme alone misses the 1 % of BENCHMARKS.md. The 2 %
    // here is a regression guard on that drift (it was set after the 1.2 % was measured), not the
    // benchmark's bound.
    const double fix_sum = r.metric("area_correction_sum"), fix_max = r.metric("area_correction_max_cells");
    EXPECT_LE(std::abs(fix_sum), 0.02);
    EXPECT_LE(fix_max, 0.05);
    // ρ ∈ [1, 1000] up to 1 % of 999 (ρ from H(φ): the overshoot is 0 by construction)
    for (double rho : r.column("density_min")) EXPECT_GE(rho, 1.0 - 9.99);
    for (double rho : r.column("density_max")) EXPECT_LE(rho, 1000.0 + 9.99);
    EXPECT_LE(r.metric("density_overshoot"), 0.01);
    // bounded: the bubble rises at ≈ 0.25; the peaks at the skirts' pinch-off stay below 20× that
    double umax = 0;
    for (double u : r.column("max_velocity")) {
        ASSERT_TRUE(std::isfinite(u));
        umax = std::max(umax, u);
    }
    EXPECT_LE(umax, 5.0); // measured 1.1 at 64×128 (37.8 before the φ filter, at a pinch-off of the skirts)
    const double v = r.metric("max_rise_velocity");
    EXPECT_GT(v, 0.2); // Hysing et al. 2009, case 2: first maximum ≈ 0.25 at t ≈ 0.73
    EXPECT_LT(v, 0.3);
    // each time-step limit is positive and finite at every step
    for (const char* c : {"dt_capillary", "dt_viscous", "dt_lcfl"}) {
        const auto col = r.column(c);
        for (std::size_t k = 1; k < col.size(); ++k) EXPECT_TRUE(col[k] > 0 && std::isfinite(col[k])) << c << " row " << k;
    }
    std::printf("B3 64×128 to t = 3: max |area drift| %.2e (correction: sum %+.2e, max %.4f cells), max |u| %.3g, max v_c %.4f, "
                "y_c(3) %.4f, rise maxima %s\n",
                worst, fix_sum, fix_max, umax, v, r.metric("yc_final"), r.metrics_json.substr(r.metrics_json.find("rise_velocity_maxima"), 80).c_str());
}
