// drivers/bubbles stability (label stability): the capillary coupling at B1's parameters. A drop
// of the light B1 fluid (ρ 0.02 in 1, density ratio 50, ν = 0.0025, σ = 0.05, R = 0.15, 64², no
// gravity) at rest must stay at rest. Without the biharmonic filter of the remeshed φ
// (numerics.level_set_filter = 0) a grid-scale mode along the interface grows ~e^{10t} and max|u|
// reaches ~1 by t = 0.7 (docs/bubbles.md); with it the spurious current stays at its initial level.
#include "driver_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using pmf::test::run_scene;

namespace {

const std::vector<std::string> b1_drop = {"physics.density=[1.0, 0.02]", "physics.viscosity=[0.0025, 0.0025]",
                                          "physics.surface_tension=0.05", "initial.radii=[0.15]", "time.end=1.0",
                                          "output.pictures=[]", "output.fields=[]"};

double worst(const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m = std::max(m, std::isfinite(x) ? std::abs(x) : INFINITY);
    return m;
}

} // namespace

TEST(BubblesCapillary, DropWithB1FluidsStaysAtRest) {
    const auto r = run_scene("drivers/scenes/static_drop.toml", b1_drop);
    const auto t = r.column("time");
    ASSERT_FALSE(t.empty());
    EXPECT_NEAR(t.back(), 1.0, 1e-9) << "stopped early";
    const double umax = worst(r.column("max_velocity")), area = worst(r.column("area_drift"));
    std::printf("B1 fluids, static drop 64² to t = 1: max |u| %.3e, max |area drift| %.2e\n", umax, area);
    EXPECT_LE(umax, 1e-4); // measured 5.0e-5 (the spurious current of the initial state)
    EXPECT_LE(area, 1e-4); // measured 7.4e-6 (the filter is area-neutral)
    EXPECT_GT(r.metric("density_min"), 0.02 - 1e-12); // ρ from H(φ): within the phase values
    EXPECT_LT(r.metric("density_max"), 1.0 + 1e-12);
}

TEST(BubblesCapillary, WithoutTheFilterTheGridScaleModeGrows) {
    // the same drop without the filter, to t = 0.5: the test above can tell the difference
    auto sets = b1_drop;
    sets.push_back("numerics.level_set_filter=0");
    sets.push_back("time.end=0.5");
    const auto r = run_scene("drivers/scenes/static_drop.toml", sets);
    const double umax = worst(r.column("max_velocity"));
    std::printf("without the filter: max |u| %.3e by t = 0.5\n", umax);
    EXPECT_GT(umax, 1e-2); // measured 0.16
}
