// drivers/gas convergence: Sod (G1) L1 density errors against the exact Riemann solution (this
// suite's own solver, gas_support.hpp) for PIC and TVD over four meshes, their orders, their ratio
// and the total variation; Becker's exact viscous shock (Pr = 3/4) for the viscous and heat terms;
// the self-convergence order of a smooth nonlinear acoustic wave.
#include "gas_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace pmf;
using pmf::test::gas::Exact;
using pmf::test::gas::GasRun;
using pmf::test::gas::read_scene;

namespace {

/// Least-squares slope of log e against log h.
double order(const std::vector<int>& n, const std::vector<double>& e) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double k = double(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) {
        const double x = std::log(1.0 / n[i]), y = std::log(e[i]);
        sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

struct SodResult {
    double l1, tv;
};

/// drivers/scenes/sod.toml at N cells: L1 of ρ against exact dual-cell averages (64 samples, trapezoid
/// weights) and the total variation Σ|ρ_{i+1} − ρ_i|.
SodResult sod(int cells, const std::string& method) {
    GasRun r(read_scene("sod.toml"), {"mesh.cells=[" + std::to_string(cells) + "]", "numerics.method=" + method});
    r.advance();
    const auto rho = r.field("density");
    const int n = int(rho.size());
    const double h = 1.0 / (n - 1), t = r.sim().time();
    EXPECT_NEAR(t, 0.2, 1e-12);
    const Exact e(1, 0, 1, 0.125, 0, 0.1, 1.4);
    SodResult s{0, 0};
    for (int i = 0; i < n; ++i) {
        double a = 0;
        for (int k = 0; k < 64; ++k) a += e.density((i * h + ((k + 0.5) / 64 - 0.5) * h - 0.5) / t);
        s.l1 += (i == 0 || i == n - 1 ? 0.5 : 1.0) * std::abs(rho[i] - a / 64) * h;
        if (i + 1 < n) s.tv += std::abs(rho[i + 1] - rho[i]);
    }
    return s;
}

} // namespace

TEST(GasSod, L1ErrorsConvergeForPicAndTvd) {
    const std::vector<int> cells = {100, 200, 400, 800};
    std::vector<double> pic, tvd;
    const double tv_exact = 1.0 - 0.125; // the exact profile is monotone
    for (int n : cells) {
        const auto p = sod(n, "pic"), t = sod(n, "tvd");
        pic.push_back(p.l1), tvd.push_back(t.l1);
        std::printf("Sod N=%4d  L1 pic %.4e  tvd %.4e  ratio %.3f  TV excess pic %.2f%%  tvd %.2f%%\n", n, p.l1, t.l1,
                    p.l1 / t.l1, 100 * (p.tv / tv_exact - 1), 100 * (t.tv / tv_exact - 1));
        // TVD (MUSCL–HLLC, van Leer): the total variation within 1.1 % of the exact one (measured
        // 1.02 % at N = 100, 0.33 % at N = 800)
        EXPECT_LE(t.tv, 1.011 * tv_exact) << n;
        // PIC (sod.toml: TVD-limited Λ2 remeshing with limiter coupling ½, acoustic pressure fluxes):
        // the issue asks for 1 %; measured 0.55, 0.25, 0.12, 0.04 % at N = 100…800 (docs/gas.md;
        // with each component's own limiter it was 2.92 % at N = 100: the contact's start-up ripples)
        EXPECT_LE(p.tv, 1.01 * tv_exact) << n;
        // PIC against TVD at the same resolution: the issue asks for ≤ 1.2×; measured 1.12, 1.15,
        // 1.15, 1.12 at N = 100…800 (docs/gas.md; the price of the coupled limiters, 0.97–1.00× without)
        EXPECT_LE(p.l1, 1.2 * t.l1) << n;
    }
    // first order at the discontinuities: the issue's bound is 0.8 (measured 0.85 PIC, 0.86 TVD)
    EXPECT_GE(order(cells, pic), 0.8);
    EXPECT_GE(order(cells, tvd), 0.8);
}

TEST(GasViscous, BeckerShockProfileConvergesAtSecondOrder) {
    // Becker's steady viscous shock for Pr = 3/4 (constant μ): with H = h + u²/2 constant,
    //   x − x0 = C [u1 ln(u1 − u) − u2 ln(u − u2)] + const,  C = 8γμ / (3 m (γ + 1)(u1 − u2)),
    // (derived from the steady momentum equation m u + p − (4/3)μ u' = const). Written here again,
    // independently of drivers/gas/initial.cpp: the driver starts from its own profile, and the
    // error after t = 0.25 (half a through-flow time) measures how well the discrete viscous and
    // heat terms balance the inviscid ones.
    const double g = 1.4, mu = 0.02, M = 2.0;
    const double u1 = M, u2 = M * ((g - 1) * M * M + 2) / ((g + 1) * M * M), m = M;
    const double C = 8 * g * mu / (3 * m * (g + 1) * (u1 - u2));
    auto x_of = [&](double u) { return C * (u1 * std::log(u1 - u) - u2 * std::log(u - u2)); };
    const double shift = x_of(0.5 * (u1 + u2));
    auto rho_at = [&](double x) { // x(u) decreases from +∞ (u → u2) to −∞ (u → u1): bisection
        double lo = u2, hi = u1;
        for (int it = 0; it < 200; ++it) {
            const double mid = 0.5 * (lo + hi);
            (x_of(mid) - shift > x ? lo : hi) = mid;
        }
        return m / (0.5 * (lo + hi));
    };
    const std::string scene = R"(driver = "gas"
effects = ["viscous_stress", "heat_conduction"]
[domain]
lo = [-0.5]
hi = [0.5]
[mesh]
cells = [64]
[boundaries]
x = "outflow"
[time]
end = 0.25
cfl = 0.5
[physics]
viscosity = 0.02
prandtl = 0.75
[numerics]
stencil = "mp4"
[initial]
type = "viscous_shock"
mach = 2.0
x0 = 0.0
[output]
fields = ["density"]
)";
    for (const char* method : {"pic", "tvd"}) {
        std::vector<int> cells = {64, 128, 256};
        std::vector<double> err;
        for (int n : cells) {
            GasRun r(scene, {"mesh.cells=[" + std::to_string(n) + "]", std::string("numerics.method=") + method});
            r.advance();
            const auto rho = r.field("density");
            const int nn = int(rho.size());
            const double h = 1.0 / (nn - 1);
            double e = 0;
            for (int i = 0; i < nn; ++i) // trapezoid weights: the outflow end nodes hold half cells
                e += (i == 0 || i == nn - 1 ? 0.5 : 1.0) * std::abs(rho[i] - rho_at(-0.5 + i * h)) * h;
            err.push_back(e);
            // the driver's metric uses its own profile: the two exact solutions agree
            EXPECT_NEAR(r.metric("density_l1_error"), e, 1e-6 * e + 1e-12) << method << " " << n;
        }
        const double p = order(cells, err);
        std::printf("Becker %s: L1 %.3e %.3e %.3e  order %.2f\n", method, err[0], err[1], err[2], p);
        EXPECT_GE(p, 1.8) << method; // second-order centred viscous terms (measured in docs/gas.md)
    }
}

TEST(GasSmooth, AcousticWaveSelfConvergesAtSecondOrder) {
    // A periodic nonlinear acoustic wave (amplitude 5 %) before it steepens: Richardson estimates
    // of the order from three meshes, e(h) = ‖ρ_h − ρ_{h/2}‖₁ on the common nodes.
    const std::string scene = R"(driver = "gas"
effects = []
[domain]
lo = [0.0]
hi = [1.0]
[mesh]
cells = [64]
[time]
end = 0.3
cfl = 0.5
[initial]
type = "acoustic_wave"
amplitude = 0.05
density = 1.0
pressure = 0.7142857142857143
[output]
fields = ["density"]
)";
    for (const char* method : {"pic", "tvd"}) {
        std::vector<std::vector<double>> rho;
        for (int n : {100, 200, 400}) {
            GasRun r(scene, {"mesh.cells=[" + std::to_string(n) + "]", std::string("numerics.method=") + method});
            r.advance();
            rho.push_back(r.field("density"));
        }
        auto diff = [&](int a) {
            double e = 0;
            for (std::size_t i = 0; i < rho[a].size(); ++i) e += std::abs(rho[a][i] - rho[a + 1][2 * i]);
            return e / rho[a].size();
        };
        const double p = std::log2(diff(0) / diff(1));
        std::printf("acoustic %s: order %.2f\n", method, p);
        EXPECT_GE(p, 1.8) << method; // smooth flow: M'4 + centred terms (PIC), MUSCL (TVD) are second order
    }
}
