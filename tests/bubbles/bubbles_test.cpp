// drivers/bubbles: Hysing test case 1 (B2) at h = 1/80 against the MooNMD reference, the static
// drop (B4) under refinement, a flat stratified interface at rest, and 1 vs 2 threads.
// Reference values of B2: ../shared/BENCHMARKS.md and drivers/scenes/reference/hysing_case1_moonmd.txt
// (Hysing et al. 2009, MooNMD): min circularity 0.9013 at t = 1.900, max rise velocity 0.2417 at
// t = 0.924, y_c(3) = 1.0818.
#include "driver_support.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

using pmf::test::run_scene;
using pmf::test::run_scene_text;

namespace {

double max_of(const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m = std::max(m, std::abs(x));
    return m;
}

} // namespace

TEST(BubblesHysing, Case1AtH80WithinOnePercentOfTheReference) {
    // ~6 s on one core (BENCHMARKS.md target: each quantity within 1 % at h = 1/80)
    const auto r = run_scene("drivers/scenes/hysing_case1.toml",
                             {"mesh.cells=[80,160]", "output.pictures=[]", "output.fields=[]"}, false);
    const double c = r.metric("min_circularity"), v = r.metric("max_rise_velocity"), y = r.metric("yc_final");
    std::printf("B2 h=1/80: min c %.5f at t %.3f (ref 0.9013 at 1.900), max v %.5f at t %.3f (ref 0.2417 at 0.924), "
                "y_c(3) %.5f (ref 1.0818), area drift %.2e\n",
                c, r.metric("t_min_circularity"), v, r.metric("t_max_rise_velocity"), y, r.metric("area_drift"));
    EXPECT_NEAR(c / 0.9013, 1.0, 0.01);  // measured +0.16 %
    EXPECT_NEAR(v / 0.2417, 1.0, 0.01);  // measured −0.14 %
    EXPECT_NEAR(y / 1.0818, 1.0, 0.01);  // measured −0.06 %
    EXPECT_NEAR(r.metric("t_min_circularity"), 1.900, 0.1);   // measured 1.903
    EXPECT_NEAR(r.metric("t_max_rise_velocity"), 0.924, 0.05); // measured 0.929
    EXPECT_LE(std::abs(r.metric("area_drift")), 0.01);         // measured −6e-16 (the per-step area correction)
    EXPECT_EQ(r.metric("density_overshoot"), 0.0);             // ρ from H(φ): bounded by construction
}

TEST(BubblesStaticDrop, PressureJumpAndSpuriousCurrentsUnderRefinement) {
    // Laplace: Δp = σ/R = 24.5/0.25 = 98; the spurious velocity must decrease under refinement.
    double previous = 1e300;
    for (int n : {32, 64}) {
        const auto r = run_scene("drivers/scenes/static_drop.toml",
                                 {"mesh.cells=[" + std::to_string(n) + "," + std::to_string(n) + "]", "output.pictures=[]",
                                  "output.fields=[]"},
                                 false);
        const double e = r.metric("pressure_jump_rel_error"), u = r.metric("max_spurious_velocity");
        std::printf("B4 %d²: pressure jump error %.2e, max spurious velocity %.3e, area drift %.2e\n", n, e, u, r.metric("area_drift"));
        EXPECT_LE(std::abs(e), 0.01);  // BENCHMARKS.md: within 1 % (measured 1.1e-6, 8.6e-7)
        EXPECT_LT(u, previous);        // measured 2.8e-5 → 1.9e-6 (3.0e-5 → 5.7e-6 without the φ filter)
        EXPECT_LE(std::abs(r.metric("area_drift")), 1e-4); // measured −2.7e-6, −1.1e-7
        previous = u;
    }
}

TEST(BubblesFlat, StratifiedInterfaceAtRestStaysAtRest) {
    // Heavy fluid below a flat interface, gravity, surface tension and viscosity listed: the
    // hydrostatic state is a discrete equilibrium (torques balance on the faces), so no velocity
    // appears at all (to the projection tolerance 1e-10 of a zero right-hand side).
    const std::string scene = R"(driver = "bubbles"
effects = ["advection", "gravity", "baroclinic", "surface_tension", "viscosity"]
[domain]
lo = [0.0, 0.0]
hi = [1.0, 2.0]
[mesh]
cells = [32, 64]
[boundaries]
x = "free_slip"
y = "no_slip"
[time]
end = 1.0
lcfl = 0.5
diffusion_number = 0.9
[numerics]
operator_order = 4
projection_tolerance = 1e-10
[physics]
density = [1.0, 1000.0]
viscosity = [0.01, 10.0]
surface_tension = 24.5
gravity = [0.0, -0.98]
[initial]
type = "flat"
level = 0.8
[output]
fields = []
)";
    const auto r = run_scene_text(scene, {});
    ASSERT_GT(r.rows.size(), 50u);
    EXPECT_LE(max_of(r.column("max_velocity")), 1e-12);
    EXPECT_LE(max_of(r.column("kinetic_energy")), 1e-20);
}

TEST(BubblesRepro, OneAndTwoThreadsBitwise) {
    const std::vector<std::string> sets = {"mesh.cells=[32,64]", "time.end=1.0", "output.pictures=[]", "output.fields=[]"};
    pmf::test::RunResult a, b;
    pmf::test::with_threads(1, [&] { a = run_scene("drivers/scenes/hysing_case1.toml", sets); });
    pmf::test::with_threads(2, [&] { b = run_scene("drivers/scenes/hysing_case1.toml", sets); });
    ASSERT_EQ(a.rows.size(), b.rows.size());
    for (std::size_t k = 0; k < a.rows.size(); ++k)
        for (std::size_t c = 0; c < a.rows[k].size(); ++c)
            EXPECT_EQ(std::memcmp(&a.rows[k][c], &b.rows[k][c], sizeof(double)), 0) << "row " << k << " " << a.names[c];
    EXPECT_EQ(a.metrics_json, b.metrics_json);
}

TEST(BubblesRepro, RestartFromACheckpointContinuesBitForBit) {
    // The checkpoint holds the particles and the projection's warm starts (per slot of solves):
    // a restart after an odd number of steps, where the splitting order alternates, must go on
    // exactly as the uninterrupted run, the PCG iterations included.
    const std::vector<std::string> sets = {"mesh.cells=[32,64]", "time.end=1.0", "output.pictures=[]", "output.fields=[]"};
    const auto scene = pmf::Scene::load(pmf::test::source_dir() + "/drivers/scenes/hysing_case1.toml", sets,
                                        pmf::drivers::schema_lookup());
    const auto* d = pmf::drivers::find_driver(scene.driver());
    auto straight = d->create(scene);
    for (int k = 0; k < 15; ++k) straight->advance(1.0);
    pmf::Checkpoint c;
    straight->save(c);
    auto resumed = d->create(scene);
    resumed->load(c);
    for (int k = 0; k < 15; ++k) {
        straight->advance(1.0);
        resumed->advance(1.0);
        const auto a = straight->diagnostics(), b = resumed->diagnostics();
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t i = 0; i < a.size(); ++i)
            EXPECT_EQ(std::memcmp(&a[i], &b[i], sizeof(double)), 0) << "step " << straight->step() << " column " << i;
    }
    EXPECT_EQ(resumed->step(), straight->step());
}
