// Hard cases for the vortex-in-cell driver (label stability).
#include "driver_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

using pmf::test::run_scene;

TEST(VicStability, KirchhoffEllipseAtLagrangianCfl09) {
    // Inviscid elliptic patch, LCFL 0.9, 2000 steps (issue 4): energy and enstrophy never more
    // than 1e-3 above their initial values (checked after every step), circulation to 1e-12.
    const auto r = run_scene("drivers/scenes/kirchhoff.toml", {"output.pictures=[]"});
    const auto e = r.column("energy"), z = r.column("enstrophy"), c = r.column("circulation");
    double erise = 0, zrise = 0, cdrift = 0;
    for (std::size_t k = 0; k < e.size(); ++k) {
        erise = std::max(erise, (e[k] - e[0]) / e[0]);
        zrise = std::max(zrise, (z[k] - z[0]) / z[0]);
        cdrift = std::max(cdrift, std::abs(c[k] - c[0]) / std::abs(c[0]));
        ASSERT_TRUE(std::isfinite(e[k]) && std::isfinite(z[k]));
    }
    std::printf("  Kirchhoff: %zu steps, energy rise %.2e, enstrophy rise %.2e, circulation drift %.1e\n", e.size() - 1,
                erise, zrise, cdrift);
    EXPECT_EQ(e.size(), 2001u);
    EXPECT_LE(erise, 1e-3);
    EXPECT_LE(zrise, 1e-3);
    EXPECT_LE(cdrift, 1e-12);
}

TEST(VicStability, Inviscid3DStaysBoundedToT5) {
    // 3D Taylor–Green without viscosity at 32³ to t = 5 (issue 4), with the V3 scene's numerics
    // (transpose stretching, ω projected spectrally every step with the Hou–Li filter). At 32³ the
    // inviscid flow is resolved until t ≈ 3, after which its scales fall below the mesh: the
    // scheme must then lose energy, never gain it. Stated bounds: finite everywhere; energy never
    // above E0 by more than 3e-3 relative (measured 1.55e-3, from the splitting's step-to-step
    // alternation); loss for t ≤ 4 at most 2 % (measured
    // 1.2 %); |ω|max ≤ 10 |ω0|max (measured 7.3×). Before the spectral projection and the filter
    // the energy rose 12 % by t = 5 and |ω|max reached 19×.
    const auto r = run_scene("drivers/scenes/taylor_green_3d.toml",
                             {"mesh.cells=[32,32,32]", "time.end=5", "effects=[\"advection\", \"stretching\"]",
                              "physics.viscosity=0", "reference.until=0", "output.pictures=[]", "output.fields_interval=0"});
    const auto e = r.column("energy"), w = r.column("max_vorticity"), t = r.column("time");
    double rise = 0, loss4 = 0, wmax = 0;
    for (std::size_t k = 0; k < e.size(); ++k) {
        ASSERT_TRUE(std::isfinite(e[k]) && std::isfinite(w[k])) << "step " << k;
        rise = std::max(rise, (e[k] - e[0]) / e[0]);
        if (t[k] <= 4) loss4 = std::max(loss4, (e[0] - e[k]) / e[0]);
        wmax = std::max(wmax, w[k]);
    }
    std::printf("  inviscid TGV 32³: %zu steps, max (E − E0)/E0 = %.2e, loss for t ≤ 4 %.2e, max |ω| %.1f (initial %.1f)\n",
                e.size() - 1, rise, loss4, wmax, w[0]);
    EXPECT_NEAR(t.back(), 5.0, 1e-9);
    EXPECT_LE(rise, 3e-3);
    EXPECT_LE(loss4, 2e-2);
    EXPECT_LE(wmax, 10 * w[0]);
}

TEST(VicStability, Re1600At64CubedNeverGainsEnergy) {
    // V3 (Re = 1600) at 64³ to t = 10, through the peak of dissipation: 64³ resolves the flow only
    // to t ≈ 5 (kmax η ≈ 0.4 at the peak), the hard regime for a vortex method without a subgrid
    // model. With the V3 scene's numerics the energy must never rise above its running minimum
    // by more than 2e-3 relative (measured 9.6e-4: the first steps' splitting alternation) and must
    // stay within 10 % of the 512³ spectral DNS (drivers/scenes/reference/tgv_re1600_spectral512.dat;
    // measured ≤ 7.1 % with the scene's order-20 filter, 8.2 % with order 36: under-resolution
    // dissipates). Without the spectral projection and the
    // filter this run diverged at t ≈ 5.5; at 48³ it still gains 12 % near t = 9 (docs/vic.md).
    const auto r = run_scene("drivers/scenes/taylor_green_3d.toml",
                             {"mesh.cells=[64,64,64]", "time.end=10", "reference.until=10", "output.pictures=[]",
                              "output.fields_interval=0"});
    const auto e = r.column("energy"), w = r.column("max_vorticity"), t = r.column("time");
    double run_min = e[0], rise = 0, wmax = 0;
    for (std::size_t k = 0; k < e.size(); ++k) {
        ASSERT_TRUE(std::isfinite(e[k]) && std::isfinite(w[k])) << "step " << k;
        run_min = std::min(run_min, e[k]);
        rise = std::max(rise, (e[k] - run_min) / run_min);
        wmax = std::max(wmax, w[k]);
    }
    std::printf("  V3 64³ to t = 10: %zu steps, energy rise over its running minimum %.2e, max |E − E_ref|/E_ref %.3f, max |ω| %.1f\n",
                e.size() - 1, rise, r.metric("energy_max_rel_error_t8"), wmax);
    EXPECT_NEAR(t.back(), 10.0, 1e-9);
    EXPECT_LE(rise, 2e-3);
    EXPECT_LE(r.metric("energy_max_rel_error_t8"), 0.10);
    EXPECT_LE(wmax, 25 * w[0]); // measured 22.2 / 2.0
}
