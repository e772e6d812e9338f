// MatterSim's camera images: one sim::Renderer per scan, made and used exactly as `navbridge
// render` makes and uses its own (the same scene load, RenderConfig defaults, bodyCamera and
// renderView), so an image equals the command's at the same camera pixel for pixel.

#include "python/scene_images.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <list>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "bridge/world/world.h"
#include "python/world_dirs.h"
#include "python/worlds.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/render/render.h"
#include "sim/scene.h"

namespace navbridge::python {
namespace {

namespace fs = std::filesystem;

// Renderers kept at once (each holds its scene's buffers): a batch rarely spans more scans.
constexpr std::size_t kMaxRenderers = 8;

class RendererImages : public SceneImages {
 public:
  explicit RendererImages(const EmbodimentOptions& o)
      : path_(o.nav_graph_path), dataset_(o.dataset_path), world_dirs_(worldDirsOf(path_)) {
    if (world_dirs_.empty() && !fs::exists(fs::path(o.nav_graph_path) / "scans.txt")) {
      throw InputError(o.nav_graph_path, "",
                       "not a connectivity folder (no scans.txt), a world folder (no world.yaml) "
                       "or a folder of worlds");
    }
  }

  void render(const CameraRequest& r, CameraImages& out) override {
    sim::RenderConfig config;
    config.width = r.width;
    config.height = r.height;
    config.vfov_deg = radToDeg(r.vfov_rad);
    Entry& e = entry(r.scan, config);
    sim::BodySpec body;
    body.camera_height_m = r.camera_height_m;
    const sim::CameraPose camera =
        sim::bodyCamera(Eigen::Vector3d(r.p_W_floor[0], r.p_W_floor[1], r.p_W_floor[2]),
                        r.heading_rad, r.elevation_rad, body);
    e.renderer->renderView(camera, r.depth ? (sim::kRgb | sim::kDepth) : sim::kRgb, view_);
    const std::size_t n = static_cast<std::size_t>(view_.width) * view_.height;
    out.width = view_.width;
    out.height = view_.height;
    out.bgr.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      out.bgr[3 * i] = view_.rgb[3 * i + 2];
      out.bgr[3 * i + 1] = view_.rgb[3 * i + 1];
      out.bgr[3 * i + 2] = view_.rgb[3 * i];
    }
    // MatterSim's (and Matterport3D's, and sim::writeDepthPng's) unit: 0.25 mm, value / 4000
    // = metres, rounded, 0 = no reading.
    out.depth.clear();
    if (r.depth) {
      out.depth.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        const double q = std::round(static_cast<double>(view_.depth_m[i]) * 4000.0);
        out.depth[i] = static_cast<std::uint16_t>(std::clamp(q, 0.0, 65535.0));
      }
    }
  }

 private:
  struct Entry {
    std::string scan;
    std::shared_ptr<const sim::Scene> scene;
    std::unique_ptr<sim::Renderer> renderer;
  };

  // The scan's renderer for `config`, most recently used first; a new size or field of view
  // makes a new renderer of the same scene.
  Entry& entry(const std::string& scan, const sim::RenderConfig& config) {
    auto it = std::find_if(entries_.begin(), entries_.end(),
                           [&](const Entry& e) { return e.scan == scan; });
    if (it == entries_.end()) {
      Entry e;
      e.scan = scan;
      e.scene = loadScanScene(scan);
      entries_.push_front(std::move(e));
      if (entries_.size() > kMaxRenderers) entries_.pop_back();
    } else if (it != entries_.begin()) {
      entries_.splice(entries_.begin(), entries_, it);
    }
    Entry& e = entries_.front();
    const sim::RenderConfig* have = e.renderer ? &e.renderer->config() : nullptr;
    if (!have || have->width != config.width || have->height != config.height ||
        have->vfov_deg != config.vfov_deg) {
      e.renderer.reset();
      e.renderer =
          std::make_unique<sim::Renderer>(*e.scene, config, "setCameraResolution/setCameraVFOV");
    }
    return e;
  }

  std::shared_ptr<const sim::Scene> loadScanScene(const std::string& scan) {
    if (world_dirs_.empty()) {
      sim::SceneLoadOptions so;
      so.up_axis = sim::UpAxis::kZ;
      return std::make_shared<const sim::Scene>(sim::loadScene(scanMeshPath(dataset_, scan), so));
    }
    if (dir_of_.empty()) {
      bridge::WorldLoadOptions graph_only;
      graph_only.load_mesh = false;
      for (const auto& dir : world_dirs_) dir_of_[bridge::loadWorld(dir, graph_only).name()] = dir;
    }
    auto it = dir_of_.find(scan);
    if (it == dir_of_.end()) {
      // The scan is known (the state is on it): a graph beside the world folders.
      throw InputError(path_, "", worldFolderMissing(path_, scan));
    }
    bridge::World w = bridge::loadWorld(it->second);
    return std::make_shared<const sim::Scene>(std::move(*w.scene));
  }

  std::string path_;
  std::string dataset_;
  std::vector<std::string> world_dirs_;
  std::map<std::string, std::string> dir_of_;  // world name -> folder
  std::list<Entry> entries_;
  sim::ViewImage view_;
};

}  // namespace

std::unique_ptr<SceneImages> makeSceneImages(const EmbodimentOptions& options) {
  return std::make_unique<RendererImages>(options);
}

}  // namespace navbridge::python
