// drivers/gas at unit level: scene validation, the HLLC flux, exact conservation (periodic box to
// round-off; closed box: mass and energy with the trapezoid weights of vertex-centred walls), the
// wall parities, and the driver's exact-Riemann metric against this suite's own solver.
#include "drivers/gas/gas_metrics.hpp"
#include "drivers/gas/gas_rhs.hpp"
#include "drivers/gas/riemann_exact.hpp"
#include "gas_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace pmf;
using pmf::test::gas::Exact;
using pmf::test::gas::GasRun;

namespace {

const std::string sod1d = R"(driver = "gas"
effects = []
[domain]
lo = [0.0]
hi = [1.0]
[mesh]
cells = [64]
[boundaries]
x = "outflow"
[time]
end = 0.2
cfl = 0.5
[initial]
type = "riemann"
[output]
fields = ["density", "velocity", "pressure"]
)";

// A periodic box with every effect: compressible Taylor–Green flow, viscous and conducting.
const std::string tg2d = R"(driver = "gas"
effects = ["viscous_stress", "heat_conduction"]
[domain]
lo = [0.0, 0.0]
hi = [1.0, 1.0]
[mesh]
cells = [48, 48]
[time]
end = 1.0
cfl = 0.5
[physics]
viscosity = 0.002
prandtl = 0.72
[initial]
type = "taylor_green"
amplitude = 0.8
density = 1.0
pressure = 0.714285714285714
)";

// A closed box: no-slip walls on three sides and a symmetry plane, the Daru–Tenaud set-up small.
const std::string box2d = R"(driver = "gas"
effects = ["viscous_stress", "heat_conduction"]
[domain]
lo = [0.0, 0.0]
hi = [1.0, 0.5]
[mesh]
cells = [64, 32]
[boundaries]
x = "no_slip"
y_lo = "no_slip"
y_hi = "symmetry"
[time]
end = 1.0
cfl = 0.5
[physics]
viscosity = 0.005
prandtl = 0.73
[initial]
type = "riemann"
left = [120.0, 0.0, 85.71428571428571]
right = [1.2, 0.0, 0.8571428571428571]
[output]
fields = ["momentum"]
)";

std::string error_of(const std::string& text, const std::vector<std::string>& sets) {
    try {
        GasRun r(text, sets);
        return "";
    } catch (const SceneError& e) {
        return e.what();
    }
}

/// Σ w U over the nodes with trapezoid weights (½ on the boundary nodes of non-periodic axes), from
/// the driver's own diagnostics (mass, momentum, energy columns).
std::vector<double> totals(Simulation& s) {
    const auto names = s.diagnostic_names();
    const auto v = s.diagnostics();
    std::vector<double> t;
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == "mass" || names[k].rfind("momentum", 0) == 0 || names[k] == "energy") t.push_back(v[k]);
    return t;
}

} // namespace

TEST(GasScene, BadScenesFailNamingTheKeyAndWhatIsAllowed) {
    EXPECT_EQ(error_of(sod1d, {}), "");
    struct Case {
        std::vector<std::string> sets;
        std::string key, what;
    };
    const std::vector<Case> cases = {
        {{"boundaries.x=wall"}, "boundaries.x", "is not allowed"},
        {{"effects=[\"viscous_stress\"]"}, "physics.viscosity", "need physics.viscosity > 0"},
        {{"physics.viscosity=0.01"}, "physics.viscosity", "neither viscous_stress nor heat_conduction"},
        {{"physics.prandtl=0.7"}, "physics.prandtl", "heat_conduction is not listed"},
        {{"time.cfl=1.5"}, "time.cfl", "at most 1"},
        {{"initial.type=riemann2d"}, "initial.type", "2D initial condition"},
        {{"output.pictures=[\"density\"]"}, "output.pictures", "1D scenes have no pictures"},
        {{"effects=[\"viscous_stress\", \"heat_conduction\"]", "physics.viscosity=0.01", "physics.prandtl=0.72",
          "initial.type=viscous_shock"},
         "physics.prandtl",
         "Pr = 0.75"},
        {{"initial.left=[-1.0, 0.0, 1.0]"}, "initial.left", "must be positive"},
        {{"numerics.method=fv"}, "numerics.method", "is not allowed"},
        {{"analysis.shock_boundary_layer=true"}, "analysis.shock_boundary_layer", "2D analysis"},
        {{"numerics.stencil=mp5"}, "numerics.stencil", "is not allowed"},
    };
    for (const auto& c : cases) {
        const std::string e = error_of(sod1d, c.sets);
        EXPECT_NE(e.find(c.key), std::string::npos) << c.sets[0] << " → " << e;
        EXPECT_NE(e.find(c.what), std::string::npos) << c.sets[0] << " → " << e;
    }
    // a 3D scene is refused by the driver's validation
    const std::string e = error_of(R"(driver = "gas"
[domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0, 1.0, 1.0]
[mesh]
cells = [8, 8, 8]
[time]
end = 0.1
cfl = 0.5
)",
                                   {});
    EXPECT_NE(e.find("1D or 2D"), std::string::npos) << e;
}

TEST(GasFlux, HllcIsConsistentAndMirrorSymmetric) {
    const double g = 1.4;
    const double w[4] = {0.7, 0.3, -0.2, 0.9};
    double f[4];
    drivers::gas::hllc_flux(w, w, g, f);
    const double E = w[3] / (g - 1) + 0.5 * w[0] * (w[1] * w[1] + w[2] * w[2]);
    // consistency F(W, W) = physical flux (round-off tolerance)
    EXPECT_NEAR(f[0], w[0] * w[1], 1e-14);
    EXPECT_NEAR(f[1], w[0] * w[1] * w[1] + w[3], 1e-14);
    EXPECT_NEAR(f[2], w[0] * w[1] * w[2], 1e-14);
    EXPECT_NEAR(f[3], (E + w[3]) * w[1], 1e-14);
    // mirror symmetry: F(R', L') = (−F_ρ, F_m, −F_t, −F_E) for the mirrored states (u_n → −u_n),
    // which is what makes the wall nodes' half cells conservative
    const double l[4] = {1.0, 0.4, 0.1, 1.0}, rr[4] = {0.2, -0.3, 0.5, 0.3};
    const double lm[4] = {l[0], -l[1], l[2], l[3]}, rm[4] = {rr[0], -rr[1], rr[2], rr[3]};
    double a[4], b[4];
    drivers::gas::hllc_flux(l, rr, g, a);
    drivers::gas::hllc_flux(rm, lm, g, b);
    EXPECT_NEAR(b[0], -a[0], 1e-14);
    EXPECT_NEAR(b[1], a[1], 1e-14);
    EXPECT_NEAR(b[2], -a[2], 1e-14);
    EXPECT_NEAR(b[3], -a[3], 1e-14);
}

TEST(GasConservation, PeriodicBoxConservesMassMomentumEnergyToRoundOff) {
    // every PIC remeshing variant and the TVD reference, with viscosity and heat conduction
    // (lambda2_tvd with its limiters coupled across ρ, ρu, E as in sod.toml, and fully shared)
    struct Remeshing {
        std::string stencil, coupling;
    };
    const std::vector<Remeshing> remeshings = {
        {"hybrid", "0"}, {"mp4", "0"}, {"lambda2_limited", "0"}, {"lambda2_tvd", "0.5"}, {"lambda2_tvd", "1"}};
    for (const char* method : {"pic", "tvd"})
        for (const auto& [stencil, coupling] : remeshings) {
            if (std::string(method) == "tvd" && (stencil != "hybrid")) continue;
            SCOPED_TRACE(std::string(method) + " " + stencil + " κ = " + coupling);
            // a strong flow (Mach ≈ 0.9 peaks), so that the sensor flags and the limited kernel runs
            GasRun r(tg2d, {std::string("numerics.method=") + method, "numerics.stencil=" + stencil,
                         "numerics.limiter_coupling=" + coupling,
                         std::string("numerics.pressure=") + (stencil == "lambda2_tvd" ? "acoustic" : "centred"),
                         "numerics.sensor_threshold=0.002"});
            const auto t0 = totals(r.sim());
            r.advance(60);
            const auto t1 = totals(r.sim());
            ASSERT_EQ(t0.size(), 4u);
            const double scale = std::abs(t0[3]); // energy: the largest total
            for (std::size_t k = 0; k < t0.size(); ++k)
                EXPECT_NEAR(t1[k], t0[k], 1e-13 * scale) << "total " << k; // round-off over 60 steps
        }
}

TEST(GasConservation, ClosedBoxConservesMassAndEnergyAndKeepsWallParities) {
    // Walls are mirror images: ρ and E are even, so their fluxes through the wall vanish and the
    // trapezoid totals are exact; momentum is not conserved (the walls push).
    for (const char* method : {"pic", "tvd"}) {
        SCOPED_TRACE(method);
        GasRun r(box2d, {std::string("numerics.method=") + method});
        const auto t0 = totals(r.sim());
        r.advance(80);
        const auto t1 = totals(r.sim());
        EXPECT_NEAR(t1[0], t0[0], 1e-13 * t0[0]); // mass, round-off
        EXPECT_NEAR(t1[3], t0[3], 1e-13 * t0[3]); // energy, round-off
        // no-slip walls: both momentum components vanish on x = 0, x = 1 and y = 0; the symmetry
        // plane y = 0.5 has zero normal momentum
        const auto mx = r.field("momentum", 0), my = r.field("momentum", 1);
        const int nx = 65, ny = 33;
        double worst = 0;
        for (int j = 0; j < ny; ++j)
            for (int i : {0, nx - 1}) worst = std::max({worst, std::abs(mx[j * nx + i]), std::abs(my[j * nx + i])});
        for (int i = 0; i < nx; ++i) worst = std::max({worst, std::abs(mx[i]), std::abs(my[i]), std::abs(my[(ny - 1) * nx + i])});
        EXPECT_EQ(worst, 0.0); // exactly: the odd components are zero on their walls
    }
}

TEST(GasMetrics, ShockBoundaryLayerMetricsDoNotDependOnTheMesh) {
    // A synthetic Daru–Tenaud wall region on (0, 1) × (0, 0.5) at the study's three meshes:
    //  - pressure 1 → 2 across a front 1.5 cells wide (as captured): x_f = 0.59 above y = 0.19, bending
    //    left by up to 0.006 down to y = 0.14 (the rear of the lambda), then the forward leg
    //    x_f = 0.584 − 0.93 (0.14 − y), bent right into the boundary layer below y ≈ 0.015;
    //    its lines meet at x = 0.59, y = 0.14 + 0.006/0.93;
    //  - a clockwise vortex ψ = B exp(−r²/σ²) at (0.8, 0.075), σ = 0.035: ω = −100 (1 − r²/σ²) e^(−r²/σ²),
    //    negative inside r = σ, so its top is at y = 0.11;
    //  - the wall's shear layer u = 1.2 (1 − e^(−y/0.004)): ω = −300 e^(−y/0.004), stronger than the
    //    vortex three 1000×500 cells above the wall (the extraction's former band).
    const double xc = 0.8, yc = 0.075, sg = 0.035, B = -25 * sg * sg;
    const double y_triple = 0.14 + 0.006 / 0.93;
    for (int nx : {250, 500, 1000}) {
        SCOPED_TRACE(nx);
        const auto g = Grid<2>::make({nx, nx / 2}, {0.0, 0.0}, {1.0, 0.5}, {false, false});
        const double h = g.h[0];
        MeshField<2> w(g, 4, 1);
        auto front = [](double y) {
            if (y >= 0.19) return 0.59;
            if (y >= 0.14) return 0.59 - 0.006 * std::pow((0.19 - y) / 0.05, 2);
            return 0.584 - 0.93 * (0.14 - y) + 0.02 * std::exp(-y / 0.005);
        };
        for (int j = -1; j <= g.n[1]; ++j)
            for (int i = -1; i <= g.n[0]; ++i) {
                const double x = g.x(0, i), y = g.x(1, j);
                const double e = B * std::exp(-((x - xc) * (x - xc) + (y - yc) * (y - yc)) / (sg * sg));
                w.view().at(0, {i, j}) = real(1.2 * (1 - std::exp(-y / 0.004)) - 2 * (y - yc) / (sg * sg) * e);
                w.view().at(1, {i, j}) = real(2 * (x - xc) / (sg * sg) * e);
                w.view().at(2, {i, j}) = real(1.5 + 0.5 * std::tanh((x - front(y)) / (1.5 * h)));
                w.view().at(3, {i, j}) = 1;
            }
        const auto m = drivers::gas::shock_boundary_layer_metrics(g, w.view());
        // the front is found where the jump starts, a fixed number of cells ahead of x_f: both fitted
        // lines move by it, their crossing's height does not
        EXPECT_NEAR(m.reflected_shock_x, 0.59, 3 * h);
        EXPECT_NEAR(m.triple_point[0], 0.59, 3 * h);
        EXPECT_NEAR(m.triple_point[1], y_triple, 2e-3);
        // the vortex: centre at a node next to (0.8, 0.075), top where ω = 0 (linear in between: O(h²))
        EXPECT_NEAR(m.vortex_centre[0], xc, h);
        EXPECT_NEAR(m.vortex_centre[1], yc, h);
        EXPECT_NEAR(m.vortex_height, yc + sg, 1e-3);
    }
}

TEST(GasMetrics, DensityL1ErrorAgreesWithAnIndependentExactSolver) {
    GasRun r(sod1d, {});
    r.advance();
    const auto rho = r.field("density");
    const int n = int(rho.size());
    const double h = 1.0 / (n - 1), t = r.sim().time();
    const Exact e(1, 0, 1, 0.125, 0, 0.1, 1.4);
    // the test's solver against the driver's (riemann_exact.hpp): star state to 1e-10
    const drivers::gas::ExactRiemann d({1, 0, 1}, {0.125, 0, 0.1}, 1.4);
    EXPECT_NEAR(e.ps, d.p_star(), 1e-10);
    EXPECT_NEAR(e.us, d.u_star(), 1e-10);
    EXPECT_NEAR(e.ps, 0.30313, 1e-5); // Toro, Table 4.3 (test 1): p* = 0.30313, u* = 0.92745
    EXPECT_NEAR(e.us, 0.92745, 1e-5);
    double l1 = 0;
    for (int i = 0; i < n; ++i) {
        double s = 0;
        for (int k = 0; k < 64; ++k) s += e.density((i * h + ((k + 0.5) / 64 - 0.5) * h - 0.5) / t);
        l1 += (i == 0 || i == n - 1 ? 0.5 : 1.0) * std::abs(rho[i] - s / 64) * h;
    }
    // the driver averages the exact solution over 16 samples per cell, this over 64: 1 % apart at most
    EXPECT_NEAR(r.metric("density_l1_error"), l1, 0.01 * l1);
}
