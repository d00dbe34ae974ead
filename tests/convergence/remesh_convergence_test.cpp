// Remeshed advection of a smooth profile in a variable velocity field converges at the order of the
// stencil (Cottet, Etancelin, Pérignon, Picard 2014: Λp,r remeshing is consistent of order p):
// M'4 → 2, Λ4,2 → 4, Λ6,4 → 6, with Δt ∝ h (fixed CFL) and exact particle trajectories, so that
// only the remeshing error is measured. 1D (tensor and split) and 2D (tensor, and split with a
// separable velocity whose 1D flows commute, so the splitting itself is exact).
#include "engine/binning.hpp"
#include "flows.hpp"
#include "kernels/integrators.hpp"
#include "kernels/remesh.hpp"
#include "kernels/remesh_split.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace pmf;
using namespace pmf::kernels;
using test::two_pi;

namespace {

struct Rho : field::Scalar {
    static constexpr std::string_view label = "rho";
};

const auto u1 = [](double x) { return 1.0 + 0.25 * std::sin(two_pi * x); };
const auto v1 = [](double y) { return 0.8 + 0.2 * std::cos(two_pi * y); };
const auto rho0 = [](double x) { return std::exp(std::sin(two_pi * x)); };
const auto sigma0 = [](double y) { return std::exp(0.5 * std::cos(two_pi * y)); };
constexpr double T = 0.5, cfl = 0.6;

/// L∞ error at T of 1D conservative transport on N periodic cells, tensor or split remeshing.
double error_1d(std::string_view stencil, int N, bool split) {
    const auto g = Grid<1>::make({N}, {0}, {1}, {true});
    const int steps = int(std::ceil(T / (cfl * g.h[0] / 1.5)));
    const double dt = T / steps;
    MeshField<1> q(g, 1, 6), disp(g, 1, 0);
    // Node values are densities; with one particle per cell volume, Σ q h is the mass.
    for (int i = 0; i < N; ++i) q.view().at(0, {i}) = real(rho0(g.x(0, i)));
    for (int i = 0; i < N; ++i)
        disp.view().at(0, {i}) = real((test::flow_map_1d(u1, g.x(0, i), dt) - g.x(0, i)) / g.h[0]);
    ParticleSet<1, Rho> s;
    std::vector<TileRange> tiles;
    std::vector<GhostRules<1>> rules(1, ghost_rules(g));
    for (int n = 0; n < steps; ++n) {
        if (split) {
            SweepArgs<1> a;
            a.q = q.view();
            a.disp = disp.view();
            a.rules[0] = rules[0][0];
            remesh_sweep(stencil, a);
        } else {
            s.resize(N);
            for (int i = 0; i < N; ++i) {
                s.pos(0)[i] = real(g.x(0, i) + disp.view().at(0, {i}) * g.h[0]);
                s.get<Rho>()[i] = q.view().at(0, {i});
            }
            wrap_periodic(g, {s.pos(0)}, s.size());
            Binning<1> b;
            auto t = b.sort(g, s);
            remesh(s, t, q, rules, RemeshOptions{stencil, std::nullopt}, tiles);
            for (int i = 0; i < N; ++i) q.view().at(0, {i}) = s.get<Rho>()[i];
        }
    }
    double err = 0;
    for (int i = 0; i < N; ++i)
        err = std::max(err, std::abs(q.view().at(0, {i}) - test::transported_density_1d(u1, rho0, g.x(0, i), T)));
    return err;
}

/// L∞ error at T in 2D. Velocity (u1(x), v1(y)): divergent, but the x and y flows commute, so the
/// exact solution is ρ(x,T)σ(y,T) and split sweeps (x then y, exact 1D displacements) are exact in time.
double error_2d(std::string_view stencil, int N, bool split) {
    const auto g = Grid<2>::make({N, N}, {0, 0}, {1, 1}, {true, true});
    const int steps = int(std::ceil(T / (cfl * g.h[0] / 1.5)));
    const double dt = T / steps;
    MeshField<2> q(g, 1, 6), dx(g, 1, 0), dy(g, 1, 0);
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        const double x = g.x(0, i[0]), y = g.x(1, i[1]);
        q.view().at(0, i) = real(rho0(x) * sigma0(y));
        dx.view().at(0, i) = real((test::flow_map_1d(u1, x, dt) - x) / g.h[0]);
        dy.view().at(0, i) = real((test::flow_map_1d(v1, y, dt) - y) / g.h[1]);
    });
    ParticleSet<2, Rho> s;
    std::vector<TileRange> tiles;
    std::vector<GhostRules<2>> rules(1, ghost_rules(g));
    Binning<2> b;
    for (int n = 0; n < steps; ++n) {
        if (split) {
            for (int axis = 0; axis < 2; ++axis) {
                SweepArgs<2> a;
                a.q = q.view();
                a.axis = axis;
                a.disp = axis == 0 ? dx.view() : dy.view();
                a.rules[0] = rules[0][axis];
                remesh_sweep(stencil, a);
            }
        } else {
            s.resize(g.nodes());
            std::size_t p = 0;
            for_each_node<2>(g.n, [&](const Index<2>& i) {
                s.pos(0)[p] = real(g.x(0, i[0]) + dx.view().at(0, i) * g.h[0]);
                s.pos(1)[p] = real(g.x(1, i[1]) + dy.view().at(0, i) * g.h[1]);
                s.get<Rho>()[p++] = q.view().at(0, i);
            });
            wrap_periodic(g, {s.pos(0), s.pos(1)}, s.size());
            auto t = b.sort(g, s);
            remesh(s, t, q, rules, RemeshOptions{stencil, std::nullopt}, tiles);
            p = 0;
            for_each_node<2>(g.n, [&](const Index<2>& i) { q.view().at(0, i) = s.get<Rho>()[p++]; });
        }
    }
    double err = 0;
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        const double x = g.x(0, i[0]), y = g.x(1, i[1]);
        const double exact =
            test::transported_density_1d(u1, rho0, x, T) * test::transported_density_1d(v1, sigma0, y, T);
        err = std::max(err, std::abs(q.view().at(0, i) - exact));
    });
    return err;
}

/// Observed order from the last two resolutions.
template <class F>
double observed_order(F&& error, std::string_view stencil, std::initializer_list<int> Ns, bool split) {
    std::vector<double> e;
    for (int N : Ns) e.push_back(error(stencil, N, split));
    const int n0 = *(Ns.end() - 2), n1 = *(Ns.end() - 1);
    const double order = std::log(e[e.size() - 2] / e.back()) / std::log(double(n1) / n0);
    std::printf("  %-9s %s errors:", std::string(stencil).c_str(), split ? "split " : "tensor");
    for (double x : e) std::printf(" %.3e", x);
    std::printf("  order %.2f\n", order);
    return order;
}

} // namespace

// Tolerance: observed order ≥ p − 0.25 (the asymptotic rate, measured between the two finest meshes).
TEST(RemeshConvergence, OneDimensionTensorAndSplit) {
    for (bool split : {false, true}) {
        EXPECT_GE(observed_order(error_1d, "mp4", {64, 128, 256}, split), 2 - 0.25);
        EXPECT_GE(observed_order(error_1d, "lambda42", {64, 128, 256}, split), 4 - 0.25);
        EXPECT_GE(observed_order(error_1d, "lambda64", {64, 128, 256}, split), 6 - 0.25);
    }
}

TEST(RemeshConvergence, TwoDimensionsTensorAndSplit) {
    for (bool split : {false, true}) {
        EXPECT_GE(observed_order(error_2d, "mp4", {32, 64, 128}, split), 2 - 0.25);
        EXPECT_GE(observed_order(error_2d, "lambda42", {32, 64, 128}, split), 4 - 0.25);
        EXPECT_GE(observed_order(error_2d, "lambda64", {48, 64, 96}, split), 6 - 0.25);
    }
}

// The limited Λ2 kernels on the same smooth, variable-velocity 1D problem (split sweeps). Λ2 is
// second order; a limiter clips the smooth extrema of exp(sin 2πx), so the L∞ rate there is what a
// limited kernel costs. The TVD-maximal limiter (stencil.hpp limiter_tvd) keeps φ = 1 wherever the
// profile is monotone and φ ≥ 8c near extrema, where SCALES' van Leer limiter stays near φ = ½ (the
// M3 diffusion of h²/8 per sweep) on the whole profile.
TEST(RemeshConvergence, LimitedKernelsOnASmoothProfile) {
    const double tvd = observed_order(error_1d, "lambda2_tvd", {64, 128, 256}, true);
    const double scales = observed_order(error_1d, "lambda2_limited", {64, 128, 256}, true);
    const double e_tvd = error_1d("lambda2_tvd", 256, true), e_scales = error_1d("lambda2_limited", 256, true);
    std::printf("  L∞ error at 256 cells: lambda2_tvd %.3e, lambda2_limited %.3e\n", e_tvd, e_scales);
    // measured (64, 128, 256 cells): lambda2_tvd L∞ 1.65e-1, 6.32e-2, 2.06e-2, order 1.62;
    // lambda2_limited 5.67e-1, 3.60e-1, 1.83e-1, order 0.98
    EXPECT_GE(tvd, 1.5);              // between first and second order: the clipped extrema
    EXPECT_LE(scales, 1.25);          // SCALES' limiter is first order here (the test can tell them apart)
    EXPECT_LE(e_tvd, e_scales / 5.0); // measured 8.9× smaller at 256 cells
}
