// Vortex-in-cell (drivers/vic): V1 convergence orders, V2 Lamb–Oseen accuracy and circulation,
// V3 Taylor–Green against the spectral reference, V4 impulse conservation.
#include "driver_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

using pmf::test::run_scene;

namespace {
double order(double coarse, double fine) { return std::log2(coarse / fine); }

double tg_error(int n, const char* stencil, int op, const char* rk) {
    return run_scene("drivers/scenes/taylor_green_2d.toml",
                     {"mesh.cells=[" + std::to_string(n) + "," + std::to_string(n) + "]", std::string("numerics.stencil=") + stencil,
                      "numerics.operator_order=" + std::to_string(op), std::string("time.integrator=") + rk, "output.fields=[]",
                      "output.pictures=[]"},
                     false)
        .metric("vorticity_linf_error");
}
} // namespace

TEST(VicConvergence, TaylorGreen2DOrders) {
    // V1 (BENCHMARKS.md): ω = 2 sin x sin y e^{−2νt}, ν = 0.01, t = 1, fixed CFL (Δt ∝ h).
    // Issue 4: observed order ≥ 2 with M'4 + 2nd-order operators (+ RK2), ≥ 3.5 with Λ4,2 +
    // 4th-order operators + RK4 (measured: 2.02–2.08 and 3.81–3.95).
    const double a = tg_error(32, "mp4", 2, "rk2"), b = tg_error(64, "mp4", 2, "rk2");
    std::printf("  V1 M'4/fd2/RK2: %.3e → %.3e, order %.2f\n", a, b, order(a, b));
    EXPECT_GE(order(a, b), 2.0 - 0.05);
    const double c = tg_error(32, "lambda42", 4, "rk4"), d = tg_error(64, "lambda42", 4, "rk4");
    std::printf("  V1 Λ4,2/fd4/RK4: %.3e → %.3e, order %.2f\n", c, d, order(c, d));
    EXPECT_GE(order(c, d), 3.5);
}

TEST(VicRegression, LambOseen256) {
    // V2 at 256² with M'4 to t = 1 (issue 4): core L2 ≤ 0.5 %, peak ≤ 0.5 %, circulation ≤ 1e-10.
    // (Measured: peak −0.33 %, core 0.21 %, circulation 6e-15.)
    const auto r = run_scene("drivers/scenes/lamb_oseen.toml", {"output.fields=[]", "output.pictures=[]"}, false);
    std::printf("  V2: peak %.3e core %.3e circulation %.1e\n", r.metric("peak_vorticity_rel_error"),
                r.metric("core_l2_rel_error"), r.metric("circulation_drift"));
    EXPECT_LE(std::abs(r.metric("peak_vorticity_rel_error")), 5e-3);
    EXPECT_LE(r.metric("core_l2_rel_error"), 5e-3);
    EXPECT_LE(std::abs(r.metric("circulation_drift")), 1e-10);
}

TEST(VicRegression, TaylorGreen3DAgainstSpectralReference) {
    // V3 at 48³ to t = 2 against the 512³ pseudo-spectral DNS (drivers/scenes/reference/
    // tgv_re1600_spectral512.dat): energy within 0.5 % (issue 4). Measured 0.16 %.
    const auto r = run_scene("drivers/scenes/taylor_green_3d.toml",
                             {"mesh.cells=[48,48,48]", "time.end=2", "output.pictures=[]", "output.fields_interval=0"});
    const double e = r.metric("energy_max_rel_error_t8");
    std::printf("  V3 48³ t ≤ 2: max |E − E_ref|/E_ref = %.3e, divergence removed per step %.2e\n", e,
                r.metric("max_div_vorticity"));
    EXPECT_LE(e, 5e-3);
    // rms(∇·ω)/rms|ω| a step creates (spectral, removed by the projection every step; units 1/L)
    EXPECT_LE(r.metric("max_div_vorticity"), 0.05);
}

TEST(VicRegression, TaylorGreen3DOtherCouplingAndGradient) {
    // The V3 options docs/vic.md compares: sources integrated in the RK stages on the particles
    // (numerics.coupling = "unsplit"), and ∇u from the spectrum (numerics.velocity_gradient =
    // "spectral"). Each must meet the same V3 requirement as the default numerics: 48³ to t = 2,
    // energy within 0.5 % of the 512³ spectral DNS (drivers/scenes/reference/tgv_re1600_spectral512.dat).
    for (const char* option : {"numerics.coupling=unsplit", "numerics.velocity_gradient=spectral"}) {
        const auto r = run_scene("drivers/scenes/taylor_green_3d.toml", {"mesh.cells=[48,48,48]", "time.end=2", option,
                                                                         "output.pictures=[]", "output.fields_interval=0"});
        const double e = r.metric("energy_max_rel_error_t8");
        std::printf("  V3 48³ t ≤ 2, %s: max |E − E_ref|/E_ref = %.3e\n", option, e);
        EXPECT_NEAR(r.column("time").back(), 2.0, 1e-9) << option;
        EXPECT_LE(e, 5e-3) << option;
    }
}

TEST(VicRegression, VortexPairConservesImpulse) {
    // V4: two co-rotating vortices in free space. Linear impulse ∫(y, −x)ω is an invariant of the
    // viscous flow; the angular impulse ½∫|x|²ω grows as 2νΓ_total t. To t = 2 at 128².
    const auto r = run_scene("drivers/scenes/vortex_pair.toml",
                             {"mesh.cells=[127,127]", "time.end=2", "output.fields=[]", "output.pictures=[]"});
    const auto ix = r.column("impulse_x"), ang = r.column("angular_impulse"), t = r.column("time");
    EXPECT_LE(std::abs(ix.back() - ix.front()), 1e-12); // round-off: the pair is centred, I = 0
    const double expected = ang.front() + 2 * 5e-4 * 2.0 * t.back(); // Γ_total = 2
    std::printf("  V4: angular impulse %.6f → %.6f, viscous prediction %.6f\n", ang.front(), ang.back(), expected);
    EXPECT_NEAR(ang.back(), expected, 2e-3 * ang.front()); // 0.2 %: remeshing and the box edges
}
