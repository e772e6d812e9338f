#include "bridge/features/feature_export.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <thread>

#include "agent/agent.h"
#include "sim/core/error.h"
#include "sim/core/parallel.h"
#include "sim/render/render.h"

namespace navbridge::bridge {

const char* featureCameraName(FeatureCamera at) {
  return at == FeatureCamera::kBody ? "body" : "node";
}

FeatureCamera parseFeatureCamera(const std::string& text, const std::string& source) {
  if (text == "node") return FeatureCamera::kNode;
  if (text == "body") return FeatureCamera::kBody;
  throw InputError(source, "", "expected node or body, got '" + text + "'");
}

Eigen::Vector3d featureCameraPoint(const NavGraph& graph, int ix,
                                   const FeatureExportConfig& config) {
  if (config.at == FeatureCamera::kNode) return graph.position(ix);
  return graph.floorPoint(ix) + Eigen::Vector3d(0.0, 0.0, config.camera_height_m);
}

std::vector<NodeFeatures> exportWorldFeatures(const World& world, const FeatureExportConfig& config,
                                              const std::function<void(std::size_t)>& done) {
  if (!world.scene) throw InputError(world.dir, "", "feature export needs the world's mesh");
  const NavGraph& graph = *world.graph;
  const auto n = static_cast<std::size_t>(graph.size());
  std::vector<NodeFeatures> out(n);
  unsigned threads = config.threads;
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(n, 1)));
  // One worker per thread, each with its own OSMesa context and extractor (ViewObserver is not
  // thread-safe) drawing the one OpenGL copy of the scene, taking the next node; a node's values
  // depend only on its camera.
  const auto gl_scene =
      std::make_shared<const sim::RenderScene>(*world.scene, config.observation.render.textures);
  std::atomic<std::size_t> next{0};
  std::mutex done_mutex;
  std::size_t finished = 0;
  parallelFor(threads, threads, [&](std::size_t) {
    ViewObserver observer(gl_scene, *world.scene, config.observation);
    agent::Observation obs;
    for (std::size_t i = next++; i < n; i = next++) {
      const int ix = static_cast<int>(i);
      obs.candidates.clear();
      observer.observe(featureCameraPoint(graph, ix, config), obs);
      NodeFeatures& node = out[i];
      node.scan = graph.scanId();
      node.viewpoint = graph.viewpointId(ix);
      const auto size = static_cast<std::size_t>(observer.extractor().size());
      node.values.resize(sim::kPanoramaViews * size);
      for (std::size_t k = 0; k < obs.views.size(); ++k) {
        NAVBRIDGE_CHECK(obs.views[k].feature.size() == size, "feature size changed");
        std::copy(obs.views[k].feature.begin(), obs.views[k].feature.end(),
                  node.values.begin() + static_cast<std::ptrdiff_t>(k * size));
      }
      if (done) {
        std::lock_guard<std::mutex> lock(done_mutex);
        done(++finished);
      }
    }
  });
  return out;
}

}  // namespace navbridge::bridge
