// End-to-end tests of `navbridge render` and `navbridge eval --render`, headless.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bridge/world/world.h"
#include "sim/collision.h"
#include "sim/core/angles.h"
#include "sim/core/json_input.h"
#include "sim/render/contact_sheet.h"
#include "sim/render/render.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

const std::string kWorld = navbridge::testing::sourceDir() + "/worlds/house0001";
const std::string kNode = "131fd053074d6af5b976f207f35e9b33";  // house0001's first node

std::string nb() { return "env -u DISPLAY " + navbridge::testing::navbridgeCommand(); }

class RenderCli : public navbridge::testing::TempDirTest {
 protected:
  std::string smallConfig() {
    const std::string p = path("small.yaml");
    std::ofstream(p) << "width: 32\nheight: 24\nequirect_width: 64\n";
    return p;
  }
};

TEST_F(RenderCli, PanoramaWithDepthSemanticAndEquirect) {
  const auto r = runCommand(nb() + " render --world " + shellQuote(kWorld) + " --viewpoint " +
                            kNode + " --render-config " + shellQuote(smallConfig()) +
                            " --depth --semantic --equirect --out " + shellQuote(path("out")));
  ASSERT_EQ(r.status, 0) << r.output;
  for (int k = 0; k < 36; ++k) {
    char stem[8];
    std::snprintf(stem, sizeof(stem), "%02d", k);
    for (const char* kind : {"rgb_", "depth_", "semantic_"}) {
      EXPECT_TRUE(fs::exists(path("out/") + kind + stem + ".png")) << kind << stem;
    }
  }
  const sim::ViewImage eq = sim::readRgbPng(path("out/rgb_equirect.png"));
  EXPECT_EQ(eq.width, 64);
  EXPECT_EQ(eq.height, 32);
  EXPECT_EQ(sim::readRgbPng(path("out/rgb_13.png")).width, 32);
  const auto meta = nlohmann::json::parse(readFileText(path("out/views.json")));
  EXPECT_EQ(meta.at("views").size(), 36u);
  EXPECT_NEAR(meta.at("views")[13].at("heading_deg").get<double>(), 30.0, 1e-9);
  EXPECT_EQ(meta.at("views")[13].at("elevation_deg").get<double>(), 0.0);
  EXPECT_EQ(meta.at("method"), "cube_map");
}

// The sheet is 12 x 3 tiles (rows +30, 0, -30 degrees; columns headings 0..330) and each tile
// is the view's own PNG, pixel for pixel; a node's pose is on the walkable floor: no warning.
TEST_F(RenderCli, ContactSheetHoldsEachViewInItsTile) {
  const auto r = runCommand(nb() + " render --world " + shellQuote(kWorld) + " --viewpoint " +
                            kNode + " --sheet --render-config " + shellQuote(smallConfig()) +
                            " --out " + shellQuote(path("sheet")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("warning")));
  const cv::Mat sheet = cv::imread(path("sheet/rgb_sheet.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(sheet.empty());
  const sim::ContactSheetLayout layout = sim::contactSheetLayout(32, 24);
  EXPECT_EQ(sheet.cols, layout.width());
  EXPECT_EQ(sheet.rows, layout.height());
  EXPECT_EQ(sheet.cols, layout.left_px + 12 * (32 + layout.gutter_px));
  EXPECT_EQ(sheet.rows, layout.top_px + 3 * (24 + layout.gutter_px));
  // +30 degrees is the top row, heading 30 the second column.
  EXPECT_EQ(layout.tileOrigin(25).y(), layout.top_px + layout.gutter_px);
  EXPECT_EQ(layout.tileOrigin(13).x(), layout.tileOrigin(12).x() + 32 + layout.gutter_px);
  int differing_views = 0;
  for (int k = 0; k < 36; ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "sheet/rgb_%02d.png", k);
    const cv::Mat view = cv::imread(path(name), cv::IMREAD_COLOR);
    ASSERT_EQ(view.cols, 32);
    ASSERT_EQ(view.rows, 24);
    const Eigen::Vector2i o = layout.tileOrigin(k);
    const cv::Mat tile = sheet(cv::Rect(o.x(), o.y(), 32, 24));
    EXPECT_EQ(cv::countNonZero(tile.reshape(1) != view.reshape(1)), 0) << "view " << k;
    if (k > 0) {
      std::snprintf(name, sizeof(name), "sheet/rgb_%02d.png", k - 1);
      differing_views += cv::countNonZero(cv::imread(path(name)).reshape(1) != view.reshape(1)) > 0;
    }
  }
  EXPECT_GT(differing_views, 30);  // the tiles are not all one picture
  // The labels are drawn in the margins: dark pixels in the heading row and the elevation column.
  EXPECT_GT(cv::countNonZero(
                sheet(cv::Rect(layout.left_px, 0, sheet.cols - layout.left_px, layout.top_px))
                    .reshape(1) < 128),
            20);
  EXPECT_GT(
      cv::countNonZero(
          sheet(cv::Rect(0, layout.top_px, layout.left_px, sheet.rows - layout.top_px)).reshape(1) <
          128),
      20);
  const auto meta = nlohmann::json::parse(readFileText(path("sheet/views.json")));
  EXPECT_EQ(meta.at("sheet"), "rgb_sheet.png");

  const auto one = runCommand(nb() + " render --world " + shellQuote(kWorld) + " --viewpoint " +
                              kNode + " --views 1 --sheet --out " + shellQuote(path("bad")));
  EXPECT_EQ(one.status, 2);
  EXPECT_THAT(one.output, HasSubstr("--sheet: a contact sheet is of the 36 views"));
}

// Off the floor (beyond the house) and half inside an object: a warning on stderr that says
// why, and the views are still written.
TEST_F(RenderCli, WarnsWhenTheBodyCouldNotStandAtThePose) {
  const std::string base = nb() + " render --world " + shellQuote(kWorld) +
                           " --views 1 --render-config " + shellQuote(smallConfig());
  auto r = runCommand(base + " --pose 100,100,0,0 --out " + shellQuote(path("far")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("warning: the pose is outside the walkable floor: no walkable "
                                  "floor within 0.20 m of z = 0.00 m under (100.00, 100.00)"));
  EXPECT_TRUE(fs::exists(path("far/rgb_view.png")));
  r = runCommand(base + " --pose 3.25,2.37,1.5,0 --out " + shellQuote(path("air")));
  EXPECT_THAT(r.output, HasSubstr("no walkable floor within 0.20 m of z = 1.50 m"));

  // On the side of the largest object standing on the ground floor.
  const bridge::World world = bridge::loadWorld(kWorld);
  const bridge::SceneObjectInfo* big = nullptr;
  for (const auto& obj : world.objects) {
    if (obj.center.z() - obj.size.z() / 2 > 0.1 || obj.size.z() < 0.5) continue;
    if (!big || obj.size.x() * obj.size.y() > big->size.x() * big->size.y()) big = &obj;
  }
  ASSERT_NE(big, nullptr);
  const double side = big->size.x() / 2;
  const double x = big->center.x() + std::cos(big->yaw) * side;
  const double y = big->center.y() + std::sin(big->yaw) * side;
  r = runCommand(base + " --pose " + std::to_string(x) + "," + std::to_string(y) + ",0,0 --out " +
                 shellQuote(path("in")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("warning: the pose is outside the walkable floor: body default"));
  EXPECT_THAT(r.output, HasSubstr("touches the scene (object " + std::to_string(big->id) + ", " +
                                  big->label));
}

TEST_F(RenderCli, OneViewAtAPosePerViewMethod) {
  const auto r = runCommand(nb() + " render --world " + shellQuote(kWorld) +
                            " --pose 3.25,2.37,0,90 --views 1 --method per_view --render-config " +
                            shellQuote(smallConfig()) + " --out " + shellQuote(path("one")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(sim::readRgbPng(path("one/rgb_view.png")).height, 24);
}

// The files the command writes hold what the camera model and the scene say: at every pixel of
// a 7 x 5 grid, the depth PNG's range equals an FCL ray cast along the pixel's ray within 2 %
// (1 cm), and the semantic PNG's id is the id of the object the ray hits.
TEST_F(RenderCli, DepthAndIdPixelsMatchRayCastsThroughTheCameraModel) {
  const double x = 3.25, y = 2.37, heading_deg = 40.0;
  const auto r =
      runCommand(nb() + " render --world " + shellQuote(kWorld) + " --pose " + std::to_string(x) +
                 "," + std::to_string(y) + ",0," + std::to_string(heading_deg) +
                 " --views 1 --method per_view" + " --depth --semantic --render-config " +
                 shellQuote(smallConfig()) + " --out " + shellQuote(path("px")));
  ASSERT_EQ(r.status, 0) << r.output;
  const cv::Mat depth = cv::imread(path("px/depth_view.png"), cv::IMREAD_UNCHANGED);
  const cv::Mat ids = cv::imread(path("px/semantic_view.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16UC1);
  ASSERT_EQ(ids.type(), CV_16UC1);
  ASSERT_EQ(depth.cols, 32);
  ASSERT_EQ(depth.rows, 24);
  const bridge::World world = bridge::loadWorld(kWorld);
  const sim::CollisionWorld collision(*world.scene);
  sim::RenderConfig config;
  config.width = 32;
  config.height = 24;
  // The default body of `render --pose`: its camera 1.25 m above the floor point.
  const sim::CameraPose pose{{x, y, 1.25}, degToRad(heading_deg), 0.0};
  int hits = 0;
  for (int v = 2; v < 24; v += 5) {
    for (int u = 2; u < 32; u += 5) {
      SCOPED_TRACE(::testing::Message() << "pixel " << u << ", " << v);
      const Eigen::Vector3d ray = sim::pixelRay(config, pose, u + 0.5, v + 0.5);
      const double cos_axis =
          ray.dot(sim::cameraRotation(pose.heading_rad, pose.elevation_rad).col(2));
      const sim::RayHit hit = collision.castRay(pose.p_WC, pose.p_WC + 30.0 * ray);
      const double depth_m = depth.at<std::uint16_t>(v, u) / 4000.0;
      const int id = ids.at<std::uint16_t>(v, u);
      if (!hit.hit) {
        EXPECT_EQ(depth_m, 0.0);
        EXPECT_EQ(id, 0);
        continue;
      }
      ++hits;
      EXPECT_NEAR(depth_m / cos_axis, hit.distance_m, std::max(0.01, 0.02 * hit.distance_m));
      EXPECT_EQ(id, hit.object_id < 0 ? 1 : hit.object_id + 2);
    }
  }
  EXPECT_GE(hits, 30);
}

TEST_F(RenderCli, BareSceneAtAPose) {
  const auto r = runCommand(nb() + " render --scene " + shellQuote(kWorld + "/house.glb") +
                            " --pose 3.25,2.37,0,0 --views 1 --semantic --render-config " +
                            shellQuote(smallConfig()) + " --out " + shellQuote(path("bare")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(path("bare/semantic_view.png")));
  const auto e = runCommand(nb() + " render --scene " + shellQuote(kWorld + "/house.glb") +
                            " --viewpoint " + kNode + " --out " + shellQuote(path("bad")));
  EXPECT_EQ(e.status, 2);
  EXPECT_THAT(e.output, HasSubstr("--viewpoint: needs --world"));
}

TEST_F(RenderCli, InputErrorsAreClear) {
  const std::string base =
      nb() + " render --world " + shellQuote(kWorld) + " --out " + shellQuote(path("bad"));
  auto r = runCommand(base + " --viewpoint nowhere");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("connectivity.json: --viewpoint: no viewpoint nowhere in the "
                                  "graph of house0001"));
  r = runCommand(base + " --pose 1,2,3");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--pose: expected x,y,z,heading_deg (4 numbers), got '1,2,3'"));
  r = runCommand(base + " --pose 1,2,3,4 --viewpoint " + kNode);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("give exactly one of --viewpoint and --pose"));
  r = runCommand(base + " --viewpoint " + kNode + " --views 12");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--views: expected 1 or 36, got 12"));
}

TEST_F(RenderCli, EvalWithRenderingGivesTheSameRecordsForAnOracle) {
  const std::string base = nb() + " eval --world " + shellQuote(kWorld) +
                           " --episode-set val_seen_r2r --mode teleport --max-episodes 2 --quiet";
  auto off = runCommand(base + " --out " + shellQuote(path("off")));
  ASSERT_EQ(off.status, 0) << off.output;
  auto on = runCommand(base + " --render --render-config " + shellQuote(smallConfig()) +
                       " --features builtin --out " + shellQuote(path("on")));
  ASSERT_EQ(on.status, 0) << on.output;
  EXPECT_EQ(readFileText(path("off/episodes.jsonl")), readFileText(path("on/episodes.jsonl")));
  auto bad = runCommand(base + " --render --features onnx:" + shellQuote(path("absent.onnx")) +
                        " --out " + shellQuote(path("bad")));
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("absent.onnx: ONNX model not found"));
}

}  // namespace
}  // namespace navbridge
