// Rendering (issue 8 budget: 36 views at 224 x 224 of the 146 k-triangle aws_small_house in
// <= 60 ms median on one core).
//
//   BM_Panorama/<method>_<channels>/face:<F>  the 36 discretised views at one pose, by the cube
//                                             map (F = cube face size, 0 = automatic) or per
//                                             view; channels rgb or all (rgb, depth, ids).
//   BM_CubeMapOnly/face:<F>                   rendering the six faces and reading them back
//                                             (F = 32: nearly no pixels, the geometry's share).
//   BM_View                                   one 224 x 224 view.
//   BM_Observe/<features>                     one step's observation: the 36 views and four
//                                             candidate views, encoded (builtin descriptor).
//
// Scene: ../shared/data/scenes/aws_small_house/small_house.glb (y-up), skipped when absent. The
// camera is 1.25 m above a free floor point near the scene's centre. llvmpipe rasterises in the
// calling thread (LP_NUM_THREADS=0 unless set), so the CPU column is the whole work on one core,
// and it is the figure to read on a loaded machine; run under `taskset -c 0` for one core.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "bridge/episode/observations.h"
#include "sim/collision.h"
#include "sim/render/render.h"
#include "sim/scene.h"

namespace navbridge::sim {
namespace {

namespace fs = std::filesystem;

struct BenchScene {
  Scene scene;
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();
};

// A floor point near the centre with open space above, 1.25 m up.
const BenchScene* smallHouse() {
  static std::unique_ptr<BenchScene> cached;
  static bool tried = false;
  if (tried) return cached.get();
  tried = true;
  const std::string file =
      std::string(NAVBRIDGE_SHARED_DIR) + "/data/scenes/aws_small_house/small_house.glb";
  if (!fs::exists(file)) return nullptr;
  auto b = std::make_unique<BenchScene>();
  b->scene = loadScene(file, {UpAxis::kY, 1.0});
  const CollisionWorld collision(b->scene);
  const Eigen::Vector3d c = b->scene.bounds.center();
  b->p_WC = {c.x(), c.y(), b->scene.bounds.min().z() + 1.25};
  for (int ring = 0; ring < 40; ++ring) {
    bool found = false;
    for (int i = -ring; i <= ring && !found; ++i) {
      for (int j = -ring; j <= ring && !found; ++j) {
        if (std::max(std::abs(i), std::abs(j)) != ring) continue;
        const double x = c.x() + 0.5 * i, y = c.y() + 0.5 * j;
        const RayHit down = collision.groundBelow(x, y, b->scene.bounds.min().z() + 0.3, 1.0);
        if (!down.hit) continue;
        const double z = down.p_W.z();
        if (collision.castRay({x, y, z + 0.3}, {x, y, z + 2.4}).hit) continue;
        b->p_WC = {x, y, z + 1.25};
        found = true;
      }
    }
    if (found) break;
  }
  cached = std::move(b);
  return cached.get();
}

void oneThread() { setenv("LP_NUM_THREADS", "0", 0); }

void BM_Panorama(benchmark::State& state, PanoramaMethod method, unsigned channels) {
  oneThread();
  const BenchScene* b = smallHouse();
  if (!b) {
    state.SkipWithError("../shared/data/scenes/aws_small_house is absent");
    return;
  }
  RenderConfig config;
  config.panorama = method;
  config.cube_face_px = static_cast<int>(state.range(0));
  config.cull_back_faces = state.range(1) != 0;
  Renderer renderer(b->scene, config);
  Panorama pano;
  renderer.renderPanorama(b->p_WC, 0.0, channels, pano);  // warm-up: maps, buffers
  for (auto _ : state) {
    renderer.renderPanorama(b->p_WC, 0.0, channels, pano);
    benchmark::DoNotOptimize(pano.views[35].rgb.data());
  }
  state.counters["face_px"] = config.cubeFacePx();
  state.counters["triangles"] = static_cast<double>(b->scene.triangleCount());
}

void BM_CubeMapOnly(benchmark::State& state) {
  oneThread();
  const BenchScene* b = smallHouse();
  if (!b) {
    state.SkipWithError("../shared/data/scenes/aws_small_house is absent");
    return;
  }
  RenderConfig config;
  config.cube_face_px = static_cast<int>(state.range(0));
  config.cull_back_faces = true;
  Renderer renderer(b->scene, config);
  renderer.renderCubeMap(b->p_WC, kRgb);
  for (auto _ : state) renderer.renderCubeMap(b->p_WC, kRgb);
  state.counters["face_px"] = config.cubeFacePx();
}

void BM_View(benchmark::State& state) {
  oneThread();
  const BenchScene* b = smallHouse();
  if (!b) {
    state.SkipWithError("../shared/data/scenes/aws_small_house is absent");
    return;
  }
  Renderer renderer(b->scene, RenderConfig{});
  ViewImage view;
  const CameraPose pose{b->p_WC, 0.0, 0.0};
  renderer.renderView(pose, kRgb, view);
  for (auto _ : state) {
    renderer.renderView(pose, kRgb, view);
    benchmark::DoNotOptimize(view.rgb.data());
  }
}

void BM_Observe(benchmark::State& state) {
  oneThread();
  const BenchScene* b = smallHouse();
  if (!b) {
    state.SkipWithError("../shared/data/scenes/aws_small_house is absent");
    return;
  }
  bridge::ObservationConfig config;
  bridge::ViewObserver observer(b->scene, config);
  agent::Observation obs;
  obs.heading_rad = 0.3;
  obs.candidates.resize(4);
  for (int k = 0; k < 4; ++k) obs.candidates[static_cast<std::size_t>(k)].heading_rad = 1.1 * k;
  observer.observe(b->p_WC, obs);
  for (auto _ : state) {
    observer.observe(b->p_WC, obs);
    benchmark::DoNotOptimize(obs.views[35].feature.data());
  }
}

BENCHMARK_CAPTURE(BM_Panorama, cube_map_rgb, PanoramaMethod::kCubeMap, kRgb)
    ->ArgNames({"face", "cull"})
    ->Args({0, 1})
    ->Args({0, 0})
    ->Args({320, 1})
    ->Args({256, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Panorama, cube_map_all, PanoramaMethod::kCubeMap, kAllChannels)
    ->ArgNames({"face", "cull"})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Panorama, per_view_rgb, PanoramaMethod::kPerView, kRgb)
    ->ArgNames({"face", "cull"})
    ->Args({0, 1})
    ->Args({0, 0})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Panorama, per_view_all, PanoramaMethod::kPerView, kAllChannels)
    ->ArgNames({"face", "cull"})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CubeMapOnly)
    ->ArgName("face")
    ->Arg(0)
    ->Arg(256)
    ->Arg(128)
    ->Arg(32)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_View)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Observe)->Name("BM_Observe/builtin")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace navbridge::sim

BENCHMARK_MAIN();
