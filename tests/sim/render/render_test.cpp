// The OSMesa renderer: camera geometry against the camera model and FCL ray casts, the two
// panorama paths against each other, yaw shifts of panoramas and equirectangular images, golden
// images of a bundled world. Runs headless (no DISPLAY, no GPU).
//
// Golden images (tests/golden/render/) are rewritten only by scripts/make_golden_renders, which
// runs this test with NAVBRIDGE_REGENERATE_GOLDEN=1.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "bridge/world/world.h"
#include "sim/collision.h"
#include "sim/core/angles.h"
#include "sim/render/render.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::sim {
namespace {

namespace fs = std::filesystem;

constexpr int kMarker = 7;

// A floor, a far wall ring and a 0.2 m marker cube centred at `marker` (object kMarker).
Scene markerScene(const Eigen::Vector3d& marker) {
  testing::SceneBuilder b;
  b.floorRect(-10, -10, 10, 10, 0.0);
  b.wallAlongX(-10, 10, 9.0, 0.2, 0.0, 3.0, 1);
  b.wallAlongX(-10, 10, -9.0, 0.2, 0.0, 3.0, 2);
  b.wallAlongY(-9, 9, 9.0, 0.2, 0.0, 3.0, 3);
  b.wallAlongY(-9, 9, -9.0, 0.2, 0.0, 3.0, 4);
  const Eigen::Vector3d h(0.1, 0.1, 0.1);
  b.box(marker - h, marker + h, kMarker);
  return b.build("marker");
}

// Centroid (pixel coordinates, centres at +0.5) of the pixels of object `id`; false if none.
bool centroidOf(const ViewImage& v, int id, Eigen::Vector2d& c) {
  double su = 0, sv = 0;
  int n = 0;
  for (int y = 0; y < v.height; ++y) {
    for (int x = 0; x < v.width; ++x) {
      if (v.object_id[static_cast<std::size_t>(y) * v.width + x] != id) continue;
      su += x + 0.5;
      sv += y + 0.5;
      ++n;
    }
  }
  if (n == 0) return false;
  c = {su / n, sv / n};
  return true;
}

struct Diff {
  double mean = 0.0;
  int max = 0;
  double share_over_8 = 0.0;  // of channel values differing by more than 8
};

Diff rgbDiff(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  Diff d;
  EXPECT_EQ(a.size(), b.size());
  if (a.size() != b.size() || a.empty()) return d;
  double sum = 0.0;
  int over = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const int e = std::abs(int(a[i]) - int(b[i]));
    sum += e;
    d.max = std::max(d.max, e);
    over += e > 8;
  }
  d.mean = sum / static_cast<double>(a.size());
  d.share_over_8 = static_cast<double>(over) / static_cast<double>(a.size());
  return d;
}

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override { unsetenv("DISPLAY"); }
};

TEST_F(RenderTest, RunsHeadlessOnLlvmpipeOrSoftpipe) {
  const Scene scene = markerScene({0.0, 4.0, 1.25});
  Renderer r(scene, RenderConfig{});
  EXPECT_THAT(r.stats().gl_renderer,
              ::testing::AnyOf(::testing::HasSubstr("llvmpipe"), ::testing::HasSubstr("softpipe")));
}

TEST_F(RenderTest, CameraModelMatchesProjection) {
  RenderConfig c;
  c.width = 160;
  c.height = 120;
  c.vfov_deg = 60.0;
  const CameraPose pose{{0, 0, 1.25}, degToRad(20.0), degToRad(10.0)};
  // The optical axis projects to the image centre; a ray through a pixel projects back to it.
  Eigen::Vector2d px;
  ASSERT_TRUE(projectToPixel(c, pose, pose.p_WC + 3.0 * pixelRay(c, pose, 80.0, 60.0), px));
  EXPECT_NEAR(px.x(), 80.0, 1e-9);
  EXPECT_NEAR(px.y(), 60.0, 1e-9);
  ASSERT_TRUE(projectToPixel(c, pose, pose.p_WC + 2.0 * pixelRay(c, pose, 12.5, 101.5), px));
  EXPECT_NEAR(px.x(), 12.5, 1e-9);
  EXPECT_NEAR(px.y(), 101.5, 1e-9);
  // Heading 0 faces +y; +x is to the right, +z up (smaller v).
  const CameraPose ahead{{0, 0, 0}, 0.0, 0.0};
  ASSERT_TRUE(projectToPixel(c, ahead, {0.5, 5.0, 0.5}, px));
  EXPECT_GT(px.x(), 80.0);
  EXPECT_LT(px.y(), 60.0);
  EXPECT_FALSE(projectToPixel(c, ahead, {0.0, -1.0, 0.0}, px));
  // bodyCamera puts the optical centre camera_height_m above the floor point.
  BodySpec body;
  body.camera_height_m = 1.1;
  EXPECT_NEAR(bodyCamera({1, 2, 0.5}, 0.3, 0.0, body).p_WC.z(), 1.6, 1e-12);
}

// The marker's pixels centre within 2 px of where the camera model projects it, and the depth
// there equals the FCL ray-cast distance within 1%, in a pinhole view and in views resampled from
// the cube map, centred and off-centre.
TEST_F(RenderTest, MarkerProjectsWhereTheCameraModelPutsItWithRayCastDepth) {
  const Eigen::Vector3d marker(1.5, 4.0, 1.6);
  const Scene scene = markerScene(marker);
  const CollisionWorld collision(scene);
  RenderConfig c;
  c.width = 128;
  c.height = 96;
  Renderer r(scene, c);
  const Eigen::Vector3d p_WC(0.0, 0.0, 1.25);
  const Eigen::Vector3d d = marker - p_WC;
  const double toward = headingOf(d.x(), d.y());
  struct Case {
    double heading, elevation;
    bool cube;
  };
  for (const Case k :
       {Case{toward, elevationOf(d.x(), d.y(), d.z()), false}, Case{toward, 0.0, true},
        Case{toward - degToRad(12.0), degToRad(-8.0), false},
        Case{toward + degToRad(15.0), degToRad(5.0), true}}) {
    SCOPED_TRACE(::testing::Message() << "heading " << radToDeg(k.heading) << " elevation "
                                      << radToDeg(k.elevation) << (k.cube ? " cube" : " view"));
    const CameraPose pose{p_WC, k.heading, k.elevation};
    ViewImage v;
    if (k.cube) {
      r.renderCubeMap(p_WC, kAllChannels);
      r.viewFromCubeMap(k.heading, k.elevation, kAllChannels, v);
    } else {
      r.renderView(pose, kAllChannels, v);
    }
    Eigen::Vector2d expected, got;
    ASSERT_TRUE(projectToPixel(c, pose, marker, expected));
    ASSERT_TRUE(centroidOf(v, kMarker, got));
    EXPECT_LT((got - expected).norm(), 2.0) << expected.transpose() << " vs " << got.transpose();
    // Depth at the pixel nearest the projected centre: z-depth, so range = depth / cos.
    const int u = static_cast<int>(expected.x()), vv = static_cast<int>(expected.y());
    const std::size_t i = static_cast<std::size_t>(vv) * c.width + u;
    ASSERT_EQ(v.object_id[i], kMarker);
    const Eigen::Vector3d ray = pixelRay(c, pose, u + 0.5, vv + 0.5);
    const double cos_axis = ray.dot(cameraRotation(k.heading, k.elevation).col(2));
    const RayHit hit = collision.castRay(p_WC, p_WC + 20.0 * ray);
    ASSERT_TRUE(hit.hit);
    EXPECT_EQ(hit.object_id, kMarker);
    EXPECT_NEAR(v.depth_m[i] / cos_axis, hit.distance_m, 0.01 * hit.distance_m);
  }
}

TEST_F(RenderTest, NothingHitIsBlackZeroDepthAndNoHit) {
  const Scene scene = markerScene({0.0, 4.0, 1.25});
  RenderConfig c;
  c.width = c.height = 32;
  Renderer r(scene, c);
  ViewImage v;
  r.renderView({{0, 0, 1.25}, 0.0, degToRad(89.0)}, kAllChannels, v);  // up: no ceiling
  EXPECT_EQ(v.object_id[0], kNoHit);
  EXPECT_EQ(v.depth_m[0], 0.0f);
  EXPECT_EQ(v.rgb[0], 0);
}

// A panorama of the bundled house at a graph node: either path, the same world-fixed views.
class HouseRender : public RenderTest {
 protected:
  static void SetUpTestSuite() {
    world_ = new bridge::World(bridge::loadWorld(testing::sourceDir() + "/worlds/house0001"));
  }
  static void TearDownTestSuite() {
    delete world_;
    world_ = nullptr;
  }
  static Eigen::Vector3d camera() {
    return world_->graph->floorPoint(0) + Eigen::Vector3d(0, 0, BodySpec{}.camera_height_m);
  }
  static RenderConfig small() {
    RenderConfig c;
    c.width = c.height = 64;
    return c;
  }
  static bridge::World* world_;
};
bridge::World* HouseRender::world_ = nullptr;

TEST_F(HouseRender, CubeMapAndPerViewPanoramasAgree) {
  Renderer r(*world_->scene, small());
  Panorama cube, per_view;
  r.renderPanorama(camera(), 0.0, kAllChannels, PanoramaMethod::kCubeMap, cube);
  r.renderPanorama(camera(), 0.0, kAllChannels, PanoramaMethod::kPerView, per_view);
  ASSERT_EQ(cube.views.size(), 36u);
  for (int k = 0; k < 36; ++k) {
    SCOPED_TRACE(k);
    const ViewImage& a = cube.views[static_cast<std::size_t>(k)];
    const ViewImage& b = per_view.views[static_cast<std::size_t>(k)];
    const Diff d = rgbDiff(a.rgb, b.rgb);
    EXPECT_LT(d.mean, 3.0);
    EXPECT_LT(d.share_over_8, 0.08);  // edges resample differently at 64 px
    int same = 0, depth_ok = 0, both = 0;
    for (std::size_t i = 0; i < a.object_id.size(); ++i) {
      same += a.object_id[i] == b.object_id[i];
      if (a.depth_m[i] > 0 && b.depth_m[i] > 0) {
        ++both;
        depth_ok += std::abs(a.depth_m[i] - b.depth_m[i]) < 0.02 * b.depth_m[i];
      }
    }
    EXPECT_GT(same, 0.97 * static_cast<double>(a.object_id.size()));
    EXPECT_GT(depth_ok, 0.95 * both);
  }
}

// Views at base heading h + 30 deg are the views at h shifted by one heading step: view k at
// h + 30 == view k + 1 at h (same elevation row), on both paths.
TEST_F(HouseRender, YawOfOneStepShiftsTheViewsByOneIndex) {
  Renderer r(*world_->scene, small());
  const double h = degToRad(7.0);
  for (PanoramaMethod m : {PanoramaMethod::kCubeMap, PanoramaMethod::kPerView}) {
    SCOPED_TRACE(panoramaMethodName(m));
    Panorama at_h, at_h30;
    r.renderPanorama(camera(), h, kAllChannels, m, at_h);
    r.renderPanorama(camera(), h + degToRad(30.0), kAllChannels, m, at_h30);
    for (int k = 0; k < 36; ++k) {
      const int shifted = 12 * (k / 12) + (k % 12 + 1) % 12;
      const Diff d = rgbDiff(at_h30.views[static_cast<std::size_t>(k)].rgb,
                             at_h.views[static_cast<std::size_t>(shifted)].rgb);
      EXPECT_LT(d.mean, 0.05) << k;
      EXPECT_LT(d.share_over_8, 0.001) << k;
      int same = 0;
      const auto& a = at_h30.views[static_cast<std::size_t>(k)].object_id;
      const auto& b = at_h.views[static_cast<std::size_t>(shifted)].object_id;
      for (std::size_t i = 0; i < a.size(); ++i) same += a[i] == b[i];
      EXPECT_GE(same, static_cast<int>(a.size()) - 2) << k;
    }
  }
}

// A yaw that is not a multiple of 30 deg shifts the equirectangular columns by yaw / 360 * width.
TEST_F(HouseRender, YawShiftsEquirectColumns) {
  RenderConfig c = small();
  c.equirect_width = 360;  // one column a degree
  Renderer r(*world_->scene, c);
  ViewImage a, b;
  r.renderEquirect(camera(), degToRad(10.0), kAllChannels, a);
  r.renderEquirect(camera(), degToRad(10.0 + 17.0), kAllChannels, b);
  ASSERT_EQ(a.width, 360);
  ASSERT_EQ(a.height, 180);
  std::vector<std::uint8_t> shifted(a.rgb.size());
  int ids_same = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      const std::size_t dst = static_cast<std::size_t>(y) * a.width + x;
      const std::size_t src = static_cast<std::size_t>(y) * a.width + (x + 17) % a.width;
      for (int ch = 0; ch < 3; ++ch) shifted[3 * dst + ch] = a.rgb[3 * src + ch];
      ids_same += b.object_id[dst] == a.object_id[src];
    }
  }
  const Diff d = rgbDiff(b.rgb, shifted);
  EXPECT_LT(d.mean, 0.05);
  EXPECT_LT(d.share_over_8, 0.001);
  EXPECT_GE(ids_same, a.width * a.height - 4);
  // And the equirect's centre column looks along the base heading: it matches view 12's centre.
  Panorama pano;
  r.renderPanorama(camera(), degToRad(10.0), kObjectId, PanoramaMethod::kPerView, pano);
  EXPECT_EQ(a.object_id[90 * 360 + 180], pano.views[12].object_id[32 * 64 + 32]);
}

// Golden images of six views (cube-map path, 64 x 64) of house0001 at its first node.
TEST_F(HouseRender, GoldenViews) {
  const std::string dir = testing::sourceDir() + "/tests/golden/render";
  const bool regenerate = std::getenv("NAVBRIDGE_REGENERATE_GOLDEN") != nullptr;
  Renderer r(*world_->scene, small());
  Panorama pano;
  r.renderPanorama(camera(), 0.0, kRgb, pano);
  for (int k : {0, 6, 12, 15, 18, 27}) {
    char name[64];
    std::snprintf(name, sizeof(name), "house0001_node0_view%02d.png", k);
    const std::string path = dir + "/" + name;
    SCOPED_TRACE(path);
    if (regenerate) {
      fs::create_directories(dir);
      writeRgbPng(pano.views[static_cast<std::size_t>(k)], path);
      continue;
    }
    ASSERT_TRUE(fs::exists(path)) << "run scripts/make_golden_renders";
    const ViewImage golden = readRgbPng(path);
    ASSERT_EQ(golden.width, 64);
    const Diff d = rgbDiff(pano.views[static_cast<std::size_t>(k)].rgb, golden.rgb);
    EXPECT_LE(d.mean, 2.0);
    EXPECT_LE(d.max, 96);
    EXPECT_LT(d.share_over_8, 0.03);
  }
}

}  // namespace
}  // namespace navbridge::sim
