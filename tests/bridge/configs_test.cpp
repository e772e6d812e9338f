// Every file in configs/ loads with its strict loader, and the loaders reject bad files.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bridge/motion/controller.h"
#include "bridge/motion/noise.h"
#include "bridge/motion/planner.h"
#include "bridge/train/marval_train.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "sim/render/render.h"
#include "tests/common/input_error.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using navbridge::testing::inputErrorOf;

TEST(Configs, EveryFileLoads) {
  int loaded = 0;
  for (const auto& e :
       fs::recursive_directory_iterator(navbridge::testing::sourceDir() + "/configs")) {
    if (!e.is_regular_file() || e.path().extension() != ".yaml") continue;
    const std::string folder = e.path().parent_path().filename().string();
    const std::string path = e.path().string();
    SCOPED_TRACE(path);
    if (folder == "robots") {
      EXPECT_NO_THROW(sim::loadBodySpec(path));
    } else if (folder == "planner") {
      EXPECT_NO_THROW(loadPlannerConfig(path));
    } else if (folder == "controller") {
      EXPECT_NO_THROW(loadControllerConfig(path));
    } else if (folder == "render") {
      EXPECT_NO_THROW(sim::loadRenderConfig(path));
    } else if (folder == "noise") {
      EXPECT_NO_THROW(loadNoiseConfig(path));
    } else if (folder == "agents") {
      EXPECT_NO_THROW(loadMarvalTrainConfig(path));
    } else {
      ADD_FAILURE() << "no loader for configs/" << folder;
    }
    ++loaded;
  }
  EXPECT_GE(loaded, 9);
  // The shipped render default is the in-code default.
  const sim::RenderConfig r =
      sim::loadRenderConfig(navbridge::testing::sourceDir() + "/configs/render/default.yaml");
  const sim::RenderConfig rd;
  EXPECT_EQ(r.width, rd.width);
  EXPECT_EQ(r.height, rd.height);
  EXPECT_EQ(r.vfov_deg, rd.vfov_deg);
  EXPECT_EQ(r.panorama, rd.panorama);
  EXPECT_EQ(r.cube_face_px, rd.cube_face_px);
  EXPECT_EQ(r.cull_back_faces, rd.cull_back_faces);
  // The shipped defaults are the in-code defaults.
  const PlannerConfig p =
      loadPlannerConfig(navbridge::testing::sourceDir() + "/configs/planner/rrtconnect.yaml");
  const PlannerConfig d;
  EXPECT_EQ(p.max_iterations, d.max_iterations);
  EXPECT_EQ(p.resolution_m, d.resolution_m);
  EXPECT_EQ(p.start_snap_m, d.start_snap_m);
  const ControllerConfig c =
      loadControllerConfig(navbridge::testing::sourceDir() + "/configs/controller/default.yaml");
  EXPECT_EQ(c.goal_tolerance_m, ControllerConfig{}.goal_tolerance_m);
  EXPECT_DOUBLE_EQ(c.physics.dt_s, 1.0 / 120.0);
  // The LoCoBot profile: PyRobot's ILQR numbers, RobustNav's drift, every model on.
  const NoiseConfig n =
      loadNoiseConfig(navbridge::testing::sourceDir() + "/configs/noise/locobot.yaml");
  EXPECT_DOUBLE_EQ(n.along_m.sigma, 0.077);
  EXPECT_NEAR(n.yaw_rad.sigma, 0.063, 1e-3);
  EXPECT_NEAR(n.drift_rad_per_m * 0.25, 1.15 * 3.141592653589793 / 180.0, 1e-9);
  EXPECT_EQ(n.actuation, 1.0);
  EXPECT_EQ(n.localisation, 1.0);
  EXPECT_FALSE(n.off());
}

TEST(Configs, StrictLoadingNamesFileAndKey) {
  const std::string dir = fs::temp_directory_path().string();
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = dir + "/" + name;
    std::ofstream(p) << text;
    return p;
  };
  EXPECT_THAT(
      inputErrorOf([&] { loadPlannerConfig(write("nb_p1.yaml", "algorithm: astar\n")); }),
      HasSubstr("nb_p1.yaml: algorithm: expected rrtconnect, prmstar or bitstar, got astar"));
  EXPECT_THAT(inputErrorOf([&] { loadPlannerConfig(write("nb_p2.yaml", "speed: 3\n")); }),
              HasSubstr("nb_p2.yaml: speed: unknown key"));
  EXPECT_THAT(inputErrorOf([&] { loadPlannerConfig(write("nb_p3.yaml", "resolution_m: -1\n")); }),
              HasSubstr("nb_p3.yaml: resolution_m: must be >="));
  EXPECT_THAT(
      inputErrorOf([&] { loadControllerConfig(write("nb_c1.yaml", "lookahead_m: far\n")); }),
      HasSubstr("nb_c1.yaml: lookahead_m: expected a number"));
  EXPECT_THAT(
      inputErrorOf([&] { loadControllerConfig(write("nb_c2.yaml", "physics:\n  gravity: 3\n")); }),
      HasSubstr("nb_c2.yaml: physics.gravity: unknown key"));
  EXPECT_THAT(inputErrorOf([&] { loadControllerConfig(dir + "/nb_absent.yaml"); }),
              HasSubstr("nb_absent.yaml: cannot open file"));
  EXPECT_THAT(inputErrorOf([] { sim::parseRenderConfig("width: 224\nfov: 60\n", "r.yaml"); }),
              HasSubstr("r.yaml: fov: unknown key"));
  EXPECT_THAT(inputErrorOf([] { sim::parseRenderConfig("panorama: sphere\n", "r.yaml"); }),
              HasSubstr("r.yaml: panorama: expected cube_map or per_view, got 'sphere'"));
  EXPECT_THAT(inputErrorOf([] { sim::parseRenderConfig("vfov_deg: 200\n", "r.yaml"); }),
              HasSubstr("r.yaml: vfov_deg: expected degrees in (0, 150)"));
  EXPECT_THAT(inputErrorOf([] { sim::parseRenderConfig("width: 22.5\n", "r.yaml"); }),
              HasSubstr("r.yaml: width: expected an integer"));
  EXPECT_THAT(inputErrorOf([&] {
                loadNoiseConfig(write("nb_n1.yaml", "actuation:\n  along_m: {mean: 0, sd: 1}\n"));
              }),
              HasSubstr("nb_n1.yaml: actuation.along_m.sd: unknown key (accepted: mean, sigma)"));
  EXPECT_THAT(
      inputErrorOf([&] { loadNoiseConfig(write("nb_n2.yaml", "drift:\n  deg_per_m: -1\n")); }),
      HasSubstr("nb_n2.yaml: drift.deg_per_m"));
  EXPECT_THAT(inputErrorOf([&] { loadNoiseConfig(write("nb_n3.yaml", "wind: 3\n")); }),
              HasSubstr("nb_n3.yaml: wind: unknown key"));
  for (const char* f : {"nb_p1.yaml", "nb_p2.yaml", "nb_p3.yaml", "nb_c1.yaml", "nb_c2.yaml",
                        "nb_n1.yaml", "nb_n2.yaml", "nb_n3.yaml"}) {
    fs::remove(dir + "/" + f);
  }
}

}  // namespace
}  // namespace navbridge::bridge
