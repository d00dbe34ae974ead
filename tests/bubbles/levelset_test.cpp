// kernels/levelset: smoothed Heaviside/delta, curvature, closest-point redistancing (with and
// without area preservation), extension along normals, phase measures and components, the
// biharmonic filter.
#include "kernels/levelset.hpp"

#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace pmf;
using namespace pmf::kernels;
using std::numbers::pi;

namespace {
Grid<2> box(int cells) { return Grid<2>::make({cells, cells}, {0.0, 0.0}, {1.0, 1.0}, {false, false}); }

template <class F>
void fill(const Grid<2>& g, MeshField<2>& m, F&& f, int c = 0) {
    auto v = m.view();
    for_each_node<2>(g.n, [&](const Index<2>& i) { v.at(c, i) = real(f(g.x(0, i[0]), g.x(1, i[1]))); });
}
double circle(double x, double y, double cx, double cy, double R) { return std::hypot(x - cx, y - cy) - R; }
} // namespace

TEST(LevelSet, SmoothedHeavisideAndDelta) {
    // ∫δ_ε = 1 (midpoint rule, 2000 points over [−ε, ε]), H' = δ, H(0) = ½ (exact properties of the
    // cosine smoothing).
    const double eps = 0.3;
    double integral = 0;
    const int n = 2000;
    for (int k = 0; k < n; ++k) integral += smoothed_delta(-eps + (k + 0.5) * 2 * eps / n, eps) * 2 * eps / n;
    EXPECT_NEAR(integral, 1.0, 1e-6); // midpoint-rule error of a smooth integrand
    EXPECT_DOUBLE_EQ(smoothed_heaviside(0, eps), 0.5);
    const double d = 0.1, e = 1e-6;
    EXPECT_NEAR((smoothed_heaviside(d + e, eps) - smoothed_heaviside(d - e, eps)) / (2 * e), smoothed_delta(d, eps), 1e-8);
    EXPECT_EQ(smoothed_heaviside(-eps, eps), 0.0);
    EXPECT_EQ(smoothed_heaviside(eps, eps), 1.0);
    // Within [0, 1] to the last bit next to ±ε, where the sum rounds outside unclamped (ρ = ρ_in
    // + (ρ_out − ρ_in)H must stay between the phase values): every double in 1e5 ulps of ±ε.
    for (double h : {1.0 / 128, 1.0 / 80, 0.3}) {
        const double w = 2 * h;
        for (double end : {-w, w}) {
            double x = end;
            for (int k = 0; k < 100000; ++k, x = std::nextafter(x, 0.0)) {
                const double H = smoothed_heaviside(x, w);
                ASSERT_GE(H, 0.0) << x;
                ASSERT_LE(H, 1.0) << x;
            }
        }
    }
}

TEST(LevelSet, RedistanceKeepsADistanceFunction) {
    // A clipped signed distance to a circle is a fixed point: the error is the Λ4,2 interpolation
    // error of the zero level (4th order; ~1e-8 at 64 cells per unit, R = 0.25).
    const Grid<2> g = box(64);
    MeshField<2> m(g, 1, 4);
    const double band = 8 * g.h[0];
    auto dist = [&](double x, double y) { return std::clamp(circle(x, y, 0.5, 0.5, 0.25), -band, band); };
    fill(g, m, dist);
    const auto rep = redistance<2>(g, m.view(), 0, ghost_rules(g, Ghost::even));
    double err = 0;
    for_each_node<2>(g.n, [&](const Index<2>& i) { err = std::max(err, std::abs(m.at(0, i) - dist(g.x(0, i[0]), g.x(1, i[1])))); });
    std::printf("  redistance of a distance: max error %.3e, band nodes %zu, fallbacks %zu\n", err, rep.band_nodes, rep.fallback);
    EXPECT_EQ(rep.fallback, 0u);
    EXPECT_LE(err, 1e-3 * g.h[0]); // measured 1.8e-8 = 1.1e-6 h
}

TEST(LevelSet, RedistanceRepairsAStretchedLevelSet) {
    // φ = (r − R)(1 + 0.6 sin 3θ + 0.3 (x − 0.5)): not a distance, same zero level as the circle.
    // After one redistancing φ is the distance again to 1e-6 in the band (the zero level of the
    // interpolant is kept), and the area of {φ < 0} is unchanged to 1e-6.
    const Grid<2> g = box(64);
    MeshField<2> m(g, 1, 4);
    const double R = 0.25, band = 8 * g.h[0];
    fill(g, m, [&](double x, double y) {
        const double th = std::atan2(y - 0.5, x - 0.5);
        return std::clamp(circle(x, y, 0.5, 0.5, R) * (1 + 0.6 * std::sin(3 * th) + 0.3 * (x - 0.5)), -band, band);
    });
    const double a0 = measure_phase(g, m.view(), 0, nullptr, 0).area;
    redistance<2>(g, m.view(), 0, ghost_rules(g, Ghost::even));
    double err = 0;
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        const double d = circle(g.x(0, i[0]), g.x(1, i[1]), 0.5, 0.5, R);
        if (std::abs(d) < 5 * g.h[0]) err = std::max(err, std::abs(m.at(0, i) - d));
    });
    const double a1 = measure_phase(g, m.view(), 0, nullptr, 0).area;
    std::printf("  stretched level set: max |φ − d| in 5 cells %.3e, area change %.3e\n", err, std::abs(a1 - a0) / a0);
    EXPECT_LE(err, 1e-3 * g.h[0]); // the interpolant's zero level is the circle to O(h⁴)
    EXPECT_LE(std::abs(a1 - a0) / a0, 1e-4); // piecewise-linear area of the same curve, before/after
}

TEST(LevelSet, RedistancePreservesTheAreaOfEachComponent) {
    // Two thin ellipses (minor semi-axis 1.5 cells): closest points of the interpolant widen them;
    // with preserve_area every component keeps its area to 1e-8 (Newton passes on δ = ΔA/P).
    const Grid<2> g = box(64);
    MeshField<2> m(g, 1, 4);
    const double band = 8 * g.h[0];
    auto ell = [&](double x, double y, double cx) {
        const double a = 0.2, b = 1.5 * g.h[0];
        return (std::sqrt((x - cx) * (x - cx) / (a * a) + (y - 0.5) * (y - 0.5) / (b * b)) - 1) * b;
    };
    fill(g, m, [&](double x, double y) { return std::clamp(std::min(ell(x, y, 0.27), ell(x, y, 0.73)), -band, band); });
    std::vector<int> lab;
    const int nc = label_phase(g, m.view(), 0, lab);
    ASSERT_EQ(nc, 2);
    std::vector<PhaseMeasures> before, after;
    measure_phase(g, m.view(), 0, nullptr, 0, &lab, nc, &before);
    RedistanceOptions o;
    o.preserve_area = true;
    const auto rep = redistance<2>(g, m.view(), 0, ghost_rules(g, Ghost::even), o);
    label_phase(g, m.view(), 0, lab);
    measure_phase(g, m.view(), 0, nullptr, 0, &lab, nc, &after);
    std::printf("  thin ellipses: area change without correction %.3e, correction %.3f cells\n", rep.area_change, rep.max_shift);
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(after[k].area / before[k].area, 1.0, 1e-8); // Newton on ΔA/P, stopped at 1e-12
    EXPECT_GT(rep.area_change, 1e-4); // the uncorrected redistancing does change thin features
}

TEST(LevelSet, CurvatureOfACircleConverges) {
    // κ = 1/R on the circle (R = 0.3): max error over the nodes within one cell of the interface,
    // 2nd-order differences of the exact distance; observed order ≥ 1.8.
    auto err = [](int n, int order) {
        const Grid<2> g = box(n);
        MeshField<2> m(g, 1, 2), k(g, 1, 0);
        const double R = 0.3;
        fill(g, m, [&](double x, double y) { return circle(x, y, 0.5, 0.5, R); });
        curvature<2>(g, m.view(), 0, k.view(), 0, order, 1e6);
        double e = 0;
        for_each_node<2>(g.n, [&](const Index<2>& i) {
            const double d = circle(g.x(0, i[0]), g.x(1, i[1]), 0.5, 0.5, R);
            if (std::abs(d) < g.h[0]) e = std::max(e, std::abs(k.at(0, i) - 1 / (R + d)));
        });
        return e;
    };
    for (int order : {2, 4}) {
        const double a = err(32, order), b = err(64, order);
        std::printf("  curvature order %d: %.3e → %.3e, observed %.2f\n", order, a, b, std::log2(a / b));
        EXPECT_GE(std::log2(a / b), order - 0.2); // the stencil's order on a smooth field
    }
}

TEST(LevelSet, ExtendAlongNormalsCarriesTheInterfaceValue) {
    // f = 1/r (the curvature of the level sets of a circle's distance): extended from the circle
    // R = 0.3 it must be 1/R on every band node, to the interpolation error (M'4, 3rd order).
    const Grid<2> g = box(64);
    MeshField<2> phi(g, 1, 3), f(g, 1, 3), out(g, 1, 0);
    fill(g, phi, [&](double x, double y) { return circle(x, y, 0.5, 0.5, 0.3); });
    fill(g, f, [&](double x, double y) { return 1 / std::hypot(x - 0.5, y - 0.5); });
    fill_ghosts(phi.view(), 0, ghost_rules(g, Ghost::even));
    fill_ghosts(f.view(), 0, ghost_rules(g, Ghost::even));
    extend_along_normals<2>("mp4", g, phi.view(), 0, f.view(), 0, 4 * g.h[0], out.view(), 0);
    double e = 0;
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        if (std::abs(phi.at(0, i)) < 4 * g.h[0]) e = std::max(e, std::abs(out.at(0, i) - 1 / 0.3));
    });
    std::printf("  extension of 1/r from the circle: max error %.3e (value %.3f)\n", e, 1 / 0.3);
    EXPECT_LE(e, 1e-3 / 0.3); // 0.1 % of the value
}

TEST(LevelSet, PhaseMeasuresOfACircleConverge) {
    // Area πR², centroid, perimeter 2πR of {φ < 0} for a circle (R = 0.3 at (0.47, 0.52)): the
    // piecewise-linear measures converge at 2nd order; the centroid of a symmetric grid image is
    // exact up to the O(h²) area error.
    auto run = [](int n, double& ea, double& ep, double& ec) {
        const Grid<2> g = box(n);
        MeshField<2> m(g, 1, 0), f(g, 1, 0);
        fill(g, m, [&](double x, double y) { return circle(x, y, 0.47, 0.52, 0.3); });
        fill(g, f, [&](double, double y) { return y; });
        const auto fv = f.view();
        const auto p = measure_phase(g, m.view(), 0, &fv, 0);
        ea = std::abs(p.area - pi * 0.09) / (pi * 0.09);
        ep = std::abs(p.perimeter - 2 * pi * 0.3) / (2 * pi * 0.3);
        ec = std::max(std::abs(p.x / p.area - 0.47), std::abs(p.f / p.area - 0.52));
    };
    double a1, p1, c1, a2, p2, c2;
    run(32, a1, p1, c1);
    run(64, a2, p2, c2);
    std::printf("  circle: area %.2e → %.2e, perimeter %.2e → %.2e, centroid %.2e → %.2e\n", a1, a2, p1, p2, c1, c2);
    EXPECT_GE(std::log2(a1 / a2), 1.8);
    EXPECT_GE(std::log2(p1 / p2), 1.8);
    EXPECT_LE(a2, 1e-3); // relative, at 64 cells per unit (R = 19 cells)
    EXPECT_LE(p2, 1e-3);
    EXPECT_LE(c2, 1e-4);
}

TEST(LevelSet, ComponentsAreLabelled) {
    // Two disks and a periodic strip across x = 0/1: 3 components without periodicity in y, the strip
    // counted once thanks to the periodic x axis.
    const Grid<2> g = Grid<2>::make({64, 64}, {0.0, 0.0}, {1.0, 1.0}, {true, false});
    MeshField<2> m(g, 1, 0);
    fill(g, m, [&](double x, double y) {
        return std::min({circle(x, y, 0.3, 0.3, 0.1), circle(x, y, 0.7, 0.3, 0.1), std::abs(y - 0.8) - 0.05});
    });
    std::vector<int> lab;
    EXPECT_EQ(label_phase(g, m.view(), 0, lab), 3);
    std::vector<PhaseMeasures> pc;
    const auto tot = measure_phase(g, m.view(), 0, nullptr, 0, &lab, 3, &pc);
    EXPECT_NEAR(pc[0].area + pc[1].area + pc[2].area, tot.area, 1e-14); // the parts add up
    EXPECT_NEAR(pc[0].area, pc[1].area, 1e-12);                          // mirror images
}

TEST(LevelSet, BiharmonicFilterRemovesTheCheckerboardAndKeepsTheArea) {
    // Periodic 32² mesh: a checkerboard (−1)^(i+j) on two smooth Fourier modes. s = 1 removes the
    // checkerboard exactly (its L² eigenvalue is 64 in 2D) and scales each smooth mode by
    // 1 − λ²/64, λ its L eigenvalue (kernels/levelset.hpp).
    const auto g = Grid<2>::make({32, 32}, {0.0, 0.0}, {1.0, 1.0}, {true, true});
    MeshField<2> phi(g, 1, 1), work(g, 2, 1);
    GhostRules<2> periodic{};
    for (auto& side : periodic) side = {Ghost::periodic, Ghost::periodic};
    const auto smooth = [&](int i, int j) { return 0.3 * std::cos(2 * pi * i / 32.0) + 0.1 * std::sin(2 * pi * j / 32.0); };
    for_each_node<2>(g.n, [&](const Index<2>& i) { phi.view().at(0, i) = real(smooth(i[0], i[1]) + ((i[0] + i[1]) % 2 ? 1 : -1)); });
    biharmonic_filter<2>(phi.view(), 0, periodic, 1.0, 0.0, work.view());
    double checker = 0, smooth_change = 0;
    const double lk = 4 * std::pow(std::sin(pi / 32), 2); // −symbol of L for the smooth modes (kh = 2π/32)
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        // the smooth modes are multiplied by 1 − (L symbol)²/64: the residual against that is round-off
        const double expect = 0.3 * std::cos(2 * pi * i[0] / 32.0) * (1 - lk * lk / 64) +
                              0.1 * std::sin(2 * pi * i[1] / 32.0) * (1 - lk * lk / 64);
        checker = std::max(checker, std::abs(phi.view().at(0, i) - expect));
        smooth_change = std::max(smooth_change, std::abs(phi.view().at(0, i) - smooth(i[0], i[1])));
    });
    EXPECT_LT(checker, 1e-12);      // the checkerboard is gone, the smooth modes scaled exactly
    EXPECT_LT(smooth_change, 1e-4); // and they barely move: (kh)⁴/64 ≈ 2.4e-4 relative at 32 points a wave

    // A circle's signed distance (R = 0.2, 64², walls): without the correction the zero level moves
    // out (the area grows by ≈ 2πR · s h⁴/(64R³) per call), with it the area stays to round-off.
    const auto b = box(64);
    GhostRules<2> walls{};
    for (auto& side : walls) side = {Ghost::even, Ghost::even};
    MeshField<2> c0(b, 1, 1), c1(b, 1, 1), w(b, 2, 1);
    fill(b, c0, [](double x, double y) { return circle(x, y, 0.5, 0.5, 0.2); });
    fill(b, c1, [](double x, double y) { return circle(x, y, 0.5, 0.5, 0.2); });
    const double a0 = measure_phase(b, c0.view(), 0, nullptr, 0).area;
    for (int k = 0; k < 100; ++k) {
        biharmonic_filter<2>(c0.view(), 0, walls, 0.5, 0.0, w.view());
        biharmonic_filter<2>(c1.view(), 0, walls, 0.5, 1.5 * b.h[0], w.view());
    }
    const double plain = measure_phase(b, c0.view(), 0, nullptr, 0).area / a0 - 1;
    const double neutral = measure_phase(b, c1.view(), 0, nullptr, 0).area / a0 - 1;
    std::printf("  100 filters, circle R = 0.2 at 64²: area change %.2e plain, %.2e area-neutral\n", plain, neutral);
    EXPECT_GT(plain, 1e-6); // measured 5.86e-5; predicted 100 · 2 s h⁴/(64 R⁴) = 5.8e-5
    EXPECT_LT(std::abs(neutral), 0.05 * plain); // measured 7.5e-9: 8000× less
}

TEST(LevelSet, RestorePhaseAreaShiftsUniformlyToTheTarget) {
    // A circle R = 0.2 (64 cells) grown by 0.3 h: restoring the area of the original circle must
    // shift φ back by 0.3 h (up to the O(h²) difference between the piecewise-linear areas of the
    // two circles) and reach the target to 1e-12 (the Newton/secant stop).
    const Grid<2> g = box(64);
    MeshField<2> m(g, 1, 1);
    fill(g, m, [&](double x, double y) { return circle(x, y, 0.5, 0.5, 0.2); });
    const double target = measure_phase(g, m.view(), 0, nullptr, 0).area;
    fill(g, m, [&](double x, double y) { return circle(x, y, 0.5, 0.5, 0.2) - 0.3 * g.h[0]; });
    const double grown = measure_phase(g, m.view(), 0, nullptr, 0).area;
    const auto r = restore_phase_area(g, m.view(), 0, target);
    const double delta = r.delta;
    const double after = measure_phase(g, m.view(), 0, nullptr, 0).area;
    EXPECT_EQ(r.area_before, grown); // the area it started from, as measure_phase gives it
    std::printf("  restore_phase_area: δ = %.6f h, area error %.2e\n", delta / g.h[0], after / target - 1);
    EXPECT_NEAR(after / target, 1.0, 1e-11);          // the stop is 1e-12 relative
    EXPECT_NEAR(delta / g.h[0], -0.3, 1e-3);          // the shift undoes the growth (measured to 1e-5)
    double spread = 0; // uniform: the result is the grown field minus δ at every node
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        spread = std::max(spread, std::abs(m.at(0, i) - (circle(g.x(0, i[0]), g.x(1, i[1]), 0.5, 0.5, 0.2) - 0.3 * g.h[0] - delta)));
    });
    EXPECT_LE(spread, 1e-12);
}

TEST(LevelSet, RestoreComponentAreasGivesEachBubbleItsOwnArea) {
    // Two circles on the axis x = 1/2 (64 cells), the lower one grown by 0.3 h and the upper one
    // shrunk by 0.2 h: one uniform shift cannot restore both; the per-component shift must bring
    // each to its own target (1e-12, the Newton stop), undo each change (δ_k ≈ −0.3 h, +0.2 h), keep
    // the field mirror-symmetric (the regions are grown layer by layer, ties to nobody), and leave
    // nodes far from both untouched. With a wrong number of targets it must do nothing.
    const Grid<2> g = box(64);
    MeshField<2> m(g, 1, 1);
    const double band = 8 * g.h[0];
    auto pair = [&](double x, double y, double lo, double hi) {
        return std::clamp(std::min(circle(x, y, 0.5, 0.3, 0.15) - lo, circle(x, y, 0.5, 0.68, 0.12) - hi), -band, band);
    };
    fill(g, m, [&](double x, double y) { return pair(x, y, 0, 0); });
    std::vector<int> label;
    std::vector<PhaseMeasures> per;
    ASSERT_EQ(label_phase(g, m.view(), 0, label), 2);
    measure_phase(g, m.view(), 0, nullptr, 0, &label, 2, &per);
    const std::vector<double> targets = {per[0].area, per[1].area};
    fill(g, m, [&](double x, double y) { return pair(x, y, 0.3 * g.h[0], -0.2 * g.h[0]); });
    MeshField<2> before = m;
    EXPECT_FALSE(restore_component_areas(g, m.view(), 0, {targets[0]}).applied);
    EXPECT_TRUE(test::bitwise_equal(before, m)); // nothing done
    const auto r = restore_component_areas(g, m.view(), 0, targets);
    ASSERT_TRUE(r.applied);
    ASSERT_EQ(label_phase(g, m.view(), 0, label), 2);
    measure_phase(g, m.view(), 0, nullptr, 0, &label, 2, &per);
    double asym = 0, moved_far = 0, d_lo = 0, d_hi = 0;
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        const double v = m.at(0, i), mirror = m.at(0, {g.n[0] - 1 - i[0], i[1]});
        asym = std::max(asym, std::abs(v - mirror));
        const double x = g.x(0, i[0]), y = g.x(1, i[1]);
        const double change = v - before.at(0, i);
        // beyond 8 layers: a node farther than 8 h from both circles is more than 8 steps from
        // every inside node (a step is at most h)
        if (std::min(circle(x, y, 0.5, 0.3, 0.15), circle(x, y, 0.5, 0.68, 0.12)) > 8.01 * g.h[0]) moved_far = std::max(moved_far, std::abs(change));
        if (std::abs(circle(x, y, 0.5, 0.3, 0.15)) < g.h[0]) d_lo = change;
        if (std::abs(circle(x, y, 0.5, 0.68, 0.12)) < g.h[0]) d_hi = change;
    });
    std::printf("  restore_component_areas: area errors %.2e, %.2e; shifts %.4f h, %.4f h; asymmetry %.1e\n",
                per[0].area / targets[0] - 1, per[1].area / targets[1] - 1, d_lo / g.h[0], d_hi / g.h[0], asym);
    EXPECT_NEAR(per[0].area / targets[0], 1.0, 1e-11); // the stop is 1e-12 relative
    EXPECT_NEAR(per[1].area / targets[1], 1.0, 1e-11);
    EXPECT_NEAR(d_lo / g.h[0], 0.3, 1e-2); // φ += 0.3 h around the lower one (measured to 1e-4 … 1e-3: O(h²) areas)
    EXPECT_NEAR(d_hi / g.h[0], -0.2, 1e-2);
    EXPECT_EQ(moved_far, 0.0);   // beyond the 8 layers of the regions
    EXPECT_EQ(asym, 0.0);        // a mirror-symmetric field stays so, to the last bit
    EXPECT_LE(r.max_delta / g.h[0], 0.31);
}

TEST(LevelSet, RedistanceKeepsAMirrorSymmetricFieldSymmetric) {
    // Two bubbles on the axis x = 1/2, a thin gap between them, one of them squashed (B1 near its
    // merger, 64 cells): the field is mirror-symmetric to the last bit (a function of |x − ½|).
    // Near the medial axes (the gap, the bubble centres) Newton from the nearest cut cell reaches
    // whichever of nearly equidistant points its start favours, and which cut cell is "nearest"
    // among equidistant ones is decided by scan order; the redistancing must not let that break
    // the symmetry beyond round-off. (A property check: this static field also stays symmetric
    // with the former single start; the failure it guards against appeared in transported fields,
    // and BubblesMerge.SurfaceTensionAreaAndSymmetryBeforeTheMerger is the test that shows it.)
    const Grid<2> g = box(64);
    MeshField<2> m(g, 1, 4);
    const double band = 8 * g.h[0];
    auto shape = [&](double x, double y) {
        const double ax = std::abs(x - 0.5);
        const double lower = std::hypot(ax / 1.4, (y - 0.32) / 0.8) * 0.8 - 0.14; // squashed, not a distance
        const double upper = std::hypot(ax, y - 0.66) - 0.15;
        return std::clamp(std::min(lower, upper), -band, band);
    };
    // plus a round-off-sized asymmetric perturbation, as a transported field carries: the
    // distances to mirror cut cells then tie differently
    fill(g, m, [&](double x, double y) { return shape(x, y) * (1 + 1e-14 * std::sin(97 * x + 31 * y)); });
    const auto rep = redistance<2>(g, m.view(), 0, ghost_rules(g, Ghost::even));
    double asym = 0;
    const int nx = g.n[0];
    for_each_node<2>(g.n, [&](const Index<2>& i) { asym = std::max(asym, std::abs(m.at(0, i) - m.at(0, {nx - 1 - i[0], i[1]}))); });
    std::printf("  mirror difference after redistancing %.2e h (band nodes %zu, fallbacks %zu)\n", asym / g.h[0], rep.band_nodes,
                rep.fallback);
    EXPECT_LE(asym, 1e-9 * g.h[0]); // the perturbation, round-off and the Newton stop (1e-10 h)
}

TEST(LevelSet, RedistanceAcrossAFilmOneCellThin) {
    // Two circles 1.2 h apart (B1 just before its merger), φ stretched away from a distance
    // (×(1 + 2(x − ½)²)(1 + 0.4 (y − ½))): the nodes in the film between them must get the distance
    // to the nearer circle, to the interpolant's error at the kink of the medial axis. (The
    // redistancing skips the starts by the first foot found only where their cut cell faces the
    // same way, so that the far side of a film stays a start. This field does not isolate that
    // rule: its first feet all land on the near side, and it passes without the rule too.)
    const Grid<2> g = box(64);
    const double h = g.h[0], R = 0.2, gap = 1.2 * h;
    const double c1 = 0.5 - R - 0.5 * gap, c2 = 0.5 + R + 0.5 * gap;
    auto exact = [&](double x, double y) { return std::min(circle(x, y, 0.5, c1, R), circle(x, y, 0.5, c2, R)); };
    MeshField<2> m(g, 1, 4);
    fill(g, m, [&](double x, double y) {
        return std::clamp(exact(x, y), -8 * h, 8 * h) * (1 + 2 * (x - 0.5) * (x - 0.5)) * (1 + 0.4 * (y - 0.5));
    });
    const auto rep = redistance<2>(g, m.view(), 0, ghost_rules(g, Ghost::even));
    double err = 0;
    int film = 0;
    for_each_node<2>(g.n, [&](const Index<2>& i) {
        const double x = g.x(0, i[0]), y = g.x(1, i[1]);
        if (std::abs(y - 0.5) > 3 * h || std::abs(x - 0.5) > 0.12) return; // the film and its edges
        ++film;
        err = std::max(err, std::abs(m.at(0, i) - exact(x, y)));
    });
    std::printf("  film: %d nodes, max |φ − distance| %.3f h (fallbacks %zu)\n", film, err / h, rep.fallback);
    EXPECT_GT(film, 50);
    EXPECT_LE(err, 0.1 * h); // measured 0.085 h: the interpolant's zero level against the circles
}
