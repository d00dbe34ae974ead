// Properties of every stencil, checked for random offsets y (KERNELS.md §2): the moments each one
// conserves to round-off, partition of unity, interpolation at nodes, symmetry, and derivatives.
#include "kernels/stencil.hpp"
#include "kernels/stencil_dispatch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace pmf::kernels;

namespace {

template <class S>
double offset_range_lo() {
    return S::centred ? -0.5 : 0.0;
}

/// Σ_k w_k(y) (k − shift − y)^m for the stencil's own convention (y measured from cell j).
template <class S>
double moment(double y, int m) {
    double w[S::support];
    S::weights(y, w);
    double s = 0;
    for (int k = 0; k < S::support; ++k) s += w[k] * std::pow(double(k - S::shift) - y, m);
    return s;
}

template <class S>
void check_stencil() {
    SCOPED_TRACE(std::string(S::name));
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int trial = 0; trial < 200; ++trial) {
        const double y = offset_range_lo<S>() + u(rng);
        // Partition of unity and the conserved moments: exact up to round-off, i.e. 1e-13 relative to
        // the size of the terms Σ_k |k − shift − y|^m (about 500 ulp: Horner on Λ8,4's coefficients,
        // up to 4.5e5/40320, loses two digits).
        EXPECT_NEAR(moment<S>(y, 0), 1.0, 1e-13);
        for (int m = 1; m < S::moments; ++m) {
            double size = 0;
            for (int k = 0; k < S::support; ++k) size += std::pow(std::abs(double(k - S::shift) - y), m);
            EXPECT_NEAR(moment<S>(y, m), 0.0, 1e-13 * size) << "moment " << m;
        }
        // Symmetry w_k(y) = w_{s-1-k}(1 - y) (centred: w_k(y) = w_{s-1-k}(-y)).
        double w[S::support], wr[S::support];
        S::weights(y, w);
        S::weights(S::centred ? -y : 1.0 - y, wr);
        for (int k = 0; k < S::support; ++k) EXPECT_NEAR(w[k], wr[S::support - 1 - k], 1e-13);
        // Derivative weights against a centred difference of the weights (error O(δ²) ≈ 1e-10).
        double dw[S::support], wp[S::support], wm[S::support];
        const double delta = 1e-5;
        S::derivative_weights(y, dw);
        S::weights(y + delta, wp);
        S::weights(y - delta, wm);
        for (int k = 0; k < S::support; ++k) EXPECT_NEAR(dw[k], (wp[k] - wm[k]) / (2 * delta), 1e-6);
    }
    // The first moment not conserved really is not (catches a table that is too good to be true).
    if (S::moments < 9) {
        double worst = 0;
        for (int trial = 0; trial < 50; ++trial) worst = std::max(worst, std::abs(moment<S>(offset_range_lo<S>() + u(rng), S::moments)));
        EXPECT_GT(worst, 1e-4);
    }
    // Interpolation at nodes: y = 0 puts all weight on node j.
    double w0[S::support];
    S::weights(0.0, w0);
    for (int k = 0; k < S::support; ++k) {
        const double expect = S::interpolating ? (k == S::shift ? 1.0 : 0.0) : w0[k];
        EXPECT_NEAR(w0[k], expect, 1e-15) << "k = " << k;
    }
    if (!S::interpolating) {
        EXPECT_LT(w0[S::shift], 1.0 - 1e-3);
    }
}

} // namespace

TEST(Stencil, CicProperties) { check_stencil<Cic>(); }
TEST(Stencil, M3Properties) {
    check_stencil<M3>();
    // M3 keeps moments 0,1 and has second moment 1/4 (KERNELS.md table).
    EXPECT_NEAR(moment<M3>(0.3, 2), 0.25, 1e-14);
}
TEST(Stencil, Lambda2Properties) { check_stencil<Lambda2>(); }
TEST(Stencil, MPrime4Properties) { check_stencil<MPrime4>(); }
TEST(Stencil, Lambda42Properties) { check_stencil<Lambda42>(); }
TEST(Stencil, Lambda64Properties) { check_stencil<Lambda64>(); }
TEST(Stencil, Lambda84Properties) { check_stencil<Lambda84>(); }

TEST(Stencil, MPrime4MatchesMonaghanClosedForm) {
    // M'4(x) = 1 − 5/2 x² + 3/2 |x|³ (|x| ≤ 1); ½(2 − |x|)²(1 − |x|) (1 ≤ |x| ≤ 2) — KERNELS.md §1.
    auto mp4 = [](double x) {
        x = std::abs(x);
        return x <= 1 ? 1 - 2.5 * x * x + 1.5 * x * x * x : x <= 2 ? 0.5 * (2 - x) * (2 - x) * (1 - x) : 0.0;
    };
    for (double y : {0.0, 0.1, 0.37, 0.5, 0.93}) {
        double w[4];
        MPrime4::weights(y, w);
        for (int k = 0; k < 4; ++k) EXPECT_NEAR(w[k], mp4(k - 1 - y), 1e-15);
    }
}

TEST(Stencil, LimitedLambda2BetweenM3AndLambda2) {
    for (double y : {-0.4, -0.1, 0.0, 0.25, 0.49}) {
        double lim0[3], lim1[3], m3[3], l2[3];
        LimitedLambda2::weights(y, 0.0, 0.0, lim0);
        LimitedLambda2::weights(y, 1.0 / 8, 1.0 / 8, lim1);
        M3::weights(y, m3);
        Lambda2::weights(y, l2);
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(lim0[k], m3[k], 1e-15);
            EXPECT_NEAR(lim1[k], l2[k], 1e-15);
        }
        double w[3];
        LimitedLambda2::weights(y, 0.03, 0.11, w);
        EXPECT_NEAR(w[0] + w[1] + w[2], 1.0, 1e-15); // mass for any limiter values
    }
    EXPECT_EQ(LimitedLambda2::limiter(0.0, 1.0, 0.2), 0.0);
    EXPECT_EQ(LimitedLambda2::limiter(1.0, -1.0, 0.2), 0.0);           // extremum: first order (M3)
    EXPECT_NEAR(LimitedLambda2::limiter(1.0, 1.0, 0.0), 0.5 * 0.25 * 0.5, 1e-15); // smooth: φ/8 = ½·¼·½
    // TVD limiter: L = max(c, min(1, 2r)/8), c = ½(½ − |y|)² (→ 1/8, the identity, as y → 0), inside
    // Harten's bound min(a, c + (¾ − y²) r), a = ½(½ + |y|)², for every y and r
    EXPECT_EQ(LimitedLambda2::limiter_tvd(1.0, -1.0, 0.0), 0.125);                 // extremum at y = 0: identity
    EXPECT_NEAR(LimitedLambda2::limiter_tvd(1.0, -1.0, 0.4), 0.5 * 0.1 * 0.1, 1e-15); // extremum: c
    EXPECT_NEAR(LimitedLambda2::limiter_tvd(1.0, 1.0, -0.3), 0.125, 1e-15);        // smooth: Λ2
    EXPECT_NEAR(LimitedLambda2::limiter_tvd(1.0, 0.2, 0.5), 0.2 / 4, 1e-15);       // min(1, 2r)/8
    for (double y : {-0.5, -0.2, 0.0, 0.1, 0.45})
        for (double r : {-2.0, 0.0, 0.05, 0.3, 1.0, 7.0}) {
            const double L = LimitedLambda2::limiter_tvd(1.0, r, y), a = 0.5 * (0.5 + std::abs(y)) * (0.5 + std::abs(y)),
                         c = 0.5 * (0.5 - std::abs(y)) * (0.5 - std::abs(y));
            EXPECT_GE(L, c - 1e-15) << y << " " << r;
            EXPECT_LE(L, std::max(c, std::min(a, c + (0.75 - y * y) * r)) + 1e-15) << y << " " << r; // Harten's bound
        }
}

TEST(Stencil, DispatchNamesMatchTypes) {
    for (auto name : stencil_names) {
        std::string_view got = dispatch_stencil(name, []<class S>() { return S::name; });
        EXPECT_EQ(got, name);
        EXPECT_EQ(stencil_names[stencil_id(name)], name);
    }
    int i = 0;
    for (auto name : stencil_names) {
        dispatch_stencil_id(i, [&]<class S>() { EXPECT_EQ(S::name, name); });
        ++i;
    }
}

TEST(Stencil, UnknownNameIsAnErrorListingTheAllowedOnes) {
    try {
        dispatch_stencil("mp6", []<class S>() {}, "p2m");
        FAIL() << "no error";
    } catch (const pmf::Error& e) {
        EXPECT_NE(std::string(e.what()).find("pmf::p2m: unknown stencil 'mp6'; allowed: cic, m3"), std::string::npos)
            << e.what();
    }
}
