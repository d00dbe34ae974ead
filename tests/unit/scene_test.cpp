// Scenes: every malformed or inconsistent scene fails before anything is written, with a message
// naming file:line:column (or the --set), the key and what is allowed.
#include "drivers/registry.hpp"
#include "engine/scene.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

using namespace pmf;

namespace {

const char* good = R"(driver = "advect"
effects = ["advection"]
[domain]
lo = [0.0, 0.0]
hi = [1.0, 1.0]
[mesh]
cells = [32, 32]
[time]
end = 0.5
cfl = 0.5
[velocity]
type = "deformation"
)";

/// Loads (schema) and validates (driver) a scene text; returns the error message or "" if accepted.
std::string error_of(const std::string& text, std::vector<std::string> sets = {}) {
    try {
        Scene s = Scene::parse(text, "bad.toml", sets, drivers::schema_lookup());
        drivers::find_driver(s.driver())->validate(s);
        return "";
    } catch (const SceneError& e) {
        return e.what();
    }
}

std::string replace(std::string s, const std::string& a, const std::string& b) {
    const auto p = s.find(a);
    EXPECT_NE(p, std::string::npos) << a;
    return s.replace(p, a.size(), b);
}

void expect_error(const std::string& text, const std::string& message, std::vector<std::string> sets = {}) {
    const std::string got = error_of(text, sets);
    EXPECT_NE(got.find(message), std::string::npos) << "expected: " << message << "\n     got: " << got;
}

} // namespace

TEST(Scene, TheGoodSceneLoadsWithDefaults) {
    EXPECT_EQ(error_of(good), "");
    Scene s = Scene::parse(good, "good.toml", {}, drivers::schema_lookup());
    EXPECT_EQ(s.dimension(), 2);
    EXPECT_EQ(s.get_string("numerics.stencil"), "mp4");            // default
    EXPECT_FALSE(s.is_set("numerics.stencil"));
    EXPECT_EQ(s.where("time.end"), "good.toml:9:1");
    EXPECT_NE(s.toml().find("stencil = 'mp4'"), std::string::npos); // resolved scene records defaults
}

TEST(Scene, MalformedScenesNameFileLineKeyAndWhatIsAllowed) {
    // 1. TOML syntax
    expect_error(replace(good, "end = 0.5", "end = = 0.5"), "bad.toml:9:7: TOML syntax error");
    // 2. unknown key, closest valid key suggested
    expect_error(replace(good, "end = 0.5", "ned = 0.5"), "bad.toml:9:1: time.ned: unknown key for driver \"advect\"; did you mean \"time.end\"?");
    // 3. unknown section key
    expect_error(replace(good, "[velocity]", "[velocty]"), "velocty.type: unknown key for driver \"advect\"; did you mean \"velocity.type\"?");
    // 4. wrong type
    expect_error(replace(good, "end = 0.5", "end = \"soon\""), "bad.toml:9:1: time.end: must be a number, got \"soon\"");
    // 5. out of range
    expect_error(replace(good, "cfl = 0.5", "cfl = -0.5"), "bad.toml:10:1: time.cfl: must be > 0, got -0.5");
    // 6. not among the allowed strings
    expect_error(replace(good, "type = \"deformation\"", "type = \"vortex\""),
                 "velocity.type: \"vortex\" is not allowed; allowed: \"uniform\", \"rotation\", \"deformation\"");
    // 7. array of the wrong length (one per axis)
    expect_error(replace(good, "hi = [1.0, 1.0]", "hi = [1.0, 1.0, 1.0]"), "domain.hi: must have 2 elements (one per axis), got 3");
    // 8. missing required key
    expect_error(replace(good, "end = 0.5\n", ""), "bad.toml: time.end: missing: required (end time)");
    // 9. unknown driver
    expect_error(replace(good, "driver = \"advect\"", "driver = \"lbm\""), "bad.toml:1:1: driver: unknown driver \"lbm\"; allowed: \"advect\"");
    // 10. effect the driver does not support
    expect_error(replace(good, "effects = [\"advection\"]", "effects = [\"advection\", \"stretching\"]"),
                 "effects: \"stretching\" is not allowed; allowed: \"advection\", \"diffusion\"");
    // 11. inconsistent: an effect without its parameter
    expect_error(replace(good, "effects = [\"advection\"]", "effects = [\"advection\", \"diffusion\"]"),
                 "physics.diffusivity: effect \"diffusion\" needs physics.diffusivity > 0");
    // 12. inconsistent: periodic on one side only
    expect_error(replace(good, "[time]", "[boundaries]\nx_lo = \"wall\"\n[time]"), "boundaries.x_lo: periodic on one side of x only (wall / periodic)");
    // 13. inconsistent: fixed dt and CFL limits together
    expect_error(replace(good, "cfl = 0.5", "cfl = 0.5\ndt = 0.01"), "time.dt: give either a fixed time.dt or time.cfl / time.lcfl limits, not both");
    // 14. inconsistent: split remeshing every other step
    expect_error(replace(good, "[velocity]", "[numerics]\nremesh = \"split\"\nremesh_interval = 2\n[velocity]"),
                 "numerics.remesh_interval: split remeshing moves particles on the lattice: it must be 1");
    // 15. inconsistent: a 3D key in a 2D scene
    expect_error(replace(good, "[time]", "[boundaries]\nz = \"wall\"\n[time]"), "boundaries.z: the scene is 2D");
    // 16. unknown stencil
    expect_error(replace(good, "[velocity]", "[numerics]\nstencil = \"mp6\"\n[velocity]"), "numerics.stencil: \"mp6\" is not allowed; allowed: \"cic\", \"m3\"");
    // 17. wrong dimension for the driver
    expect_error(replace(replace(replace(good, "lo = [0.0, 0.0]", "lo = [0.0, 0.0, 0.0]"), "hi = [1.0, 1.0]", "hi = [1.0, 1.0, 1.0]"),
                         "cells = [32, 32]", "cells = [8, 8, 8]"),
                 "domain.lo: the advect driver is 2D");
    // 18. integer expected
    expect_error(replace(good, "cells = [32, 32]", "cells = [32, 32.5]"), "mesh.cells: must be an array of integers");
    // 19. missing driver
    expect_error(replace(good, "driver = \"advect\"\n", ""), "bad.toml: driver: missing");
    // 20. no time step rule
    expect_error(replace(good, "cfl = 0.5\n", ""), "time.end: no time step rule: set time.dt, or time.cfl and/or time.lcfl");
    // 21. domain upside down
    expect_error(replace(good, "hi = [1.0, 1.0]", "hi = [1.0, -1.0]"), "domain.hi: must exceed domain.lo on every axis (axis 1)");
}

TEST(Scene, OverridesAreValidatedTheSameWay) {
    Scene s = Scene::parse(good, "good.toml", {"time.end=2", "numerics.stencil=lambda42", "mesh.cells=[64, 48]"},
                           drivers::schema_lookup());
    EXPECT_EQ(s.get_real("time.end"), 2.0);
    EXPECT_EQ(s.get_string("numerics.stencil"), "lambda42");
    EXPECT_EQ(s.get_ints("mesh.cells")[1], 48);
    EXPECT_EQ(s.where("time.end"), "--set time.end=2");
    expect_error(good, "--set time.end=-1: time.end: must be > 0, got -1", {"time.end=-1"});
    expect_error(good, "--set time.edn=1: time.edn: unknown key for driver \"advect\"; did you mean \"time.end\"?", {"time.edn=1"});
    expect_error(good, "--set numerics.stencil=mp5: numerics.stencil: \"mp5\" is not allowed", {"numerics.stencil=mp5"});
    expect_error(good, "--set timeend: expected --set path=value", {"timeend"});
}

TEST(Scene, EditDistanceSuggestions) {
    EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
    const auto* d = drivers::find_driver("advect");
    EXPECT_EQ(d->schema.closest("numerics.stencl"), "numerics.stencil");
    EXPECT_EQ(d->schema.closest("output.picture"), "output.pictures");
}

TEST(Scene, FilePathsAreTakenBesideTheSceneFile) {
    // The shipped scenes name their reference series relative to their folder, and the files are
    // in the tree (drivers/scenes/reference/): a clone runs its accuracy tests on any machine.
    namespace fs = std::filesystem;
    const char* root = std::getenv("PMF_SOURCE_DIR");
    ASSERT_NE(root, nullptr);
    const fs::path scenes = fs::canonical(fs::path(root) / "drivers" / "scenes");
    const std::pair<const char*, const char*> shipped[] = {{"taylor_green_3d.toml", "tgv_re1600_spectral512.dat"},
                                                           {"hysing_case1.toml", "hysing_case1_moonmd.txt"}};
    for (const auto& [scene, file] : shipped) {
        const Scene s = Scene::load((scenes / scene).string(), {}, drivers::schema_lookup());
        EXPECT_EQ(fs::path(s.get_string("reference.file")), scenes / "reference" / file) << scene;
        EXPECT_GT(fs::file_size(scenes / "reference" / file), 1000u) << file;
        EXPECT_NO_THROW(drivers::find_driver(s.driver())->validate(s)) << scene;
    }
    // A file that is nowhere: the error names it where the scene says it is (beside the scene
    // file), whatever the working directory.
    const Scene missing = Scene::load((scenes / "taylor_green_3d.toml").string(), {"reference.file=reference/none.dat"},
                                      drivers::schema_lookup());
    try {
        drivers::find_driver(missing.driver())->validate(missing);
        ADD_FAILURE() << "a missing reference file was accepted";
    } catch (const SceneError& e) {
        const std::string want = "reference.file: cannot open \"" + (scenes / "reference" / "none.dat").string() + "\"";
        EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
}
