// drivers/gas stability (label stability): the 123 problem (Toro test 2: two rarefactions leaving
// near-vacuum, ρ* ≈ 0.022, p* ≈ 0.0019) and the Daru–Tenaud problem at Re = 1000 (G3) on a coarse
// mesh keep ρ > 0 and p > 0 at every step and stay bounded, for PIC and TVD, without any floor.
#include "gas_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace pmf;
using pmf::test::gas::GasRun;
using pmf::test::gas::read_scene;

namespace {

double max_abs(const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m = std::max(m, std::abs(x));
    return m;
}

} // namespace

TEST(GasStability, Problem123StaysPositiveAndBounded) {
    const std::string scene = R"(driver = "gas"
effects = []
[domain]
lo = [0.0]
hi = [1.0]
[mesh]
cells = [400]
[boundaries]
x = "outflow"
[time]
end = 0.15
cfl = 0.5
[initial]
type = "riemann"
left = [1.0, -2.0, 0.4]
right = [1.0, 2.0, 0.4]
x0 = 0.5
[output]
fields = ["density", "velocity"]
)";
    // PIC as by default (the seed's centred pressure terms, hybrid M'4 / SCALES-limited Λ2), with
    // acoustic pressure fluxes, as sod.toml (acoustic fluxes, TVD-limited Λ2 everywhere), and the TVD
    // reference
    struct Variant {
        const char* name;
        std::vector<std::string> sets;
    };
    const std::vector<Variant> variants = {
        {"pic", {"numerics.method=pic"}},
        {"pic-acoustic", {"numerics.method=pic", "numerics.pressure=acoustic"}},
        {"pic-sod", {"numerics.method=pic", "numerics.pressure=acoustic", "numerics.stencil=lambda2_tvd",
                     "numerics.limiter_coupling=0.5"}},
        {"tvd", {"numerics.method=tvd"}}};
    for (const auto& [method, sets] : variants) {
        SCOPED_TRACE(method);
        GasRun r(scene, sets);
        r.advance();
        EXPECT_FALSE(r.sim().non_finite()) << "stopped early";
        EXPECT_NEAR(r.sim().time(), 0.15, 1e-12);
        // minima over the start of every step and the end (metrics): positive, no floor in the code
        EXPECT_GT(r.metric("min_density"), 0.0);
        EXPECT_GT(r.metric("min_pressure"), 0.0);
        // bounded: the exact solution has ρ ≤ 1 and |u| ≤ 2; 10 % over is an oscillation, not the flow
        EXPECT_LE(max_abs(r.field("density")), 1.1);
        EXPECT_LE(max_abs(r.field("velocity")), 2.2);
        std::printf("123 %s: min ρ %.4g, min p %.4g, positivity fallbacks %g\n", method, r.metric("min_density"),
                    r.metric("min_pressure"), r.metric("positivity_fallbacks"));
    }
}

TEST(GasStability, DaruTenaudRe1000CoarseStaysPositiveAndBounded) {
    for (const char* method : {"pic", "tvd"}) {
        SCOPED_TRACE(method);
        GasRun r(read_scene("daru_tenaud_re1000.toml"),
              {"mesh.cells=[100, 50]", std::string("numerics.method=") + method, "output.fields=[\"density\", \"velocity\"]",
               "analysis.shock_boundary_layer=false"});
        r.advance();
        EXPECT_FALSE(r.sim().non_finite()) << "stopped early";
        EXPECT_NEAR(r.sim().time(), 1.0, 1e-12);
        EXPECT_GT(r.metric("min_density"), 0.0);
        EXPECT_GT(r.metric("min_pressure"), 0.0);
        // bounded: initially ρ ≤ 120 and the gas at rest; the reflected shock compresses the shocked
        // gas to ρ ≈ 110 (G2 at t = 1) and speeds stay below Mach 3 (|u| ≲ 3)
        EXPECT_LE(max_abs(r.field("density")), 150.0);
        EXPECT_LE(max_abs(r.field("velocity")), 5.0);
    }
}
