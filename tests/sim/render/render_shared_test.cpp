// One OpenGL copy of a scene shared by several threads (sim::RenderScene): renderers drawing it
// from their own contexts, in parallel, give exactly the pixels, depths and ids a renderer with
// its own copy gives in one thread; the scene stays alive as long as a renderer uses it.

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "bridge/world/world.h"
#include "sim/render/render.h"
#include "tests/common/test_data.h"

namespace navbridge::sim {
namespace {

class SharedRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    unsetenv("DISPLAY");
    world_ = new bridge::World(bridge::loadWorld(testing::sourceDir() + "/worlds/house0001"));
  }
  static void TearDownTestSuite() {
    delete world_;
    world_ = nullptr;
  }
  static RenderConfig config() {
    RenderConfig c;
    c.width = c.height = 48;
    return c;
  }
  // Camera centres at the first few graph nodes.
  static std::vector<Eigen::Vector3d> cameras() {
    std::vector<Eigen::Vector3d> out;
    for (int i = 0; i < std::min(6, world_->graph->size()); ++i) {
      out.push_back(world_->graph->floorPoint(i) +
                    Eigen::Vector3d(0, 0, BodySpec{}.camera_height_m));
    }
    return out;
  }
  static bridge::World* world_;
};
bridge::World* SharedRender::world_ = nullptr;

// Everything a renderer makes at the cameras: each panorama's views (all channels, both paths),
// one pinhole view and one candidate-style view from the cube map.
std::vector<ViewImage> renderAll(Renderer& r, const std::vector<Eigen::Vector3d>& cameras) {
  std::vector<ViewImage> out;
  for (const Eigen::Vector3d& p : cameras) {
    for (PanoramaMethod m : {PanoramaMethod::kCubeMap, PanoramaMethod::kPerView}) {
      Panorama pano;
      r.renderPanorama(p, 0.0, kAllChannels, m, pano);
      out.insert(out.end(), pano.views.begin(), pano.views.end());
    }
    ViewImage v;
    r.renderView({p, 0.7, 0.1}, kAllChannels, v);
    out.push_back(v);
    r.renderCubeMap(p, kAllChannels);
    r.viewFromCubeMap(2.1, -0.2, kAllChannels, v);
    out.push_back(v);
  }
  return out;
}

void expectSame(const std::vector<ViewImage>& a, const std::vector<ViewImage>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(a[i].rgb, b[i].rgb);
    EXPECT_EQ(a[i].depth_m, b[i].depth_m);
    EXPECT_EQ(a[i].object_id, b[i].object_id);
  }
}

TEST_F(SharedRender, ThreadsDrawingOneSceneCopyGiveTheOneThreadPixels) {
  const std::vector<Eigen::Vector3d> cams = cameras();
  ASSERT_GE(cams.size(), 3u);
  std::vector<ViewImage> reference;
  {
    Renderer own(*world_->scene, config());  // its own copy, one thread
    reference = renderAll(own, cams);
  }
  // Something was drawn: the check is not trivially true on empty images.
  std::size_t hit = 0;
  for (const ViewImage& v : reference) {
    for (const std::int32_t id : v.object_id) hit += id != kNoHit;
  }
  ASSERT_GT(hit, reference.size() * 48 * 48 / 2);

  auto gl_scene = std::make_shared<const RenderScene>(*world_->scene, config().textures);
  EXPECT_EQ(gl_scene->stats().draw_chunks, Renderer(*world_->scene, config()).stats().draw_chunks);
  constexpr int kThreads = 4;
  std::vector<std::vector<ViewImage>> results(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      Renderer r(gl_scene, config());
      // Twice, so that the threads' draws overlap in time.
      results[static_cast<std::size_t>(t)] = renderAll(r, cams);
      results[static_cast<std::size_t>(t)] = renderAll(r, cams);
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    SCOPED_TRACE(t);
    expectSame(results[static_cast<std::size_t>(t)], reference);
  }
}

// A renderer keeps the shared scene alive; renderers made, used and dropped one after another
// leave it usable.
TEST_F(SharedRender, RendererKeepsTheSceneAlive) {
  const std::vector<Eigen::Vector3d> cams = cameras();
  Renderer own(*world_->scene, config());
  ViewImage expected;
  own.renderView({cams[0], 0.3, 0.0}, kAllChannels, expected);

  auto gl_scene = std::make_shared<const RenderScene>(*world_->scene, true);
  for (int i = 0; i < 3; ++i) {
    Renderer r(gl_scene, config());
    ViewImage v;
    r.renderView({cams[0], 0.3, 0.0}, kAllChannels, v);
    EXPECT_EQ(v.rgb, expected.rgb);
  }
  Renderer last(gl_scene, config());
  gl_scene.reset();
  ViewImage v;
  last.renderView({cams[0], 0.3, 0.0}, kAllChannels, v);
  EXPECT_EQ(v.rgb, expected.rgb);
  EXPECT_EQ(v.object_id, expected.object_id);
}

}  // namespace
}  // namespace navbridge::sim
