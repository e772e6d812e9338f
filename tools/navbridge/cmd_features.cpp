#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bridge/features/feature_export.h"
#include "bridge/features/feature_file.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "sim/core/progress.h"
#include "sim/render/render.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/output_file.h"

namespace navbridge::tools {

Command addFeatures(CLI::App& app) {
  struct Options {
    std::vector<std::string> worlds;
    std::string extractor = "builtin";
    std::string at = "node";
    std::string robot;
    std::string render_config;
    std::string format;
    unsigned threads = 1;
    bool quiet = false;
    std::string out;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--world", o->worlds, "World folders (repeatable; docs/worlds.md)")->required();
  app.add_option("--extractor", o->extractor, "Feature extractor: builtin, semantic or onnx:PATH")
      ->default_val("builtin");
  app.add_option("--at", o->at,
                 "Camera: node (the graph's camera centre) or body (--robot's camera_height_m "
                 "above the node's floor point)")
      ->default_val("node");
  app.add_option("--robot", o->robot, "Robot body whose camera height --at body uses");
  app.add_option("--render-config", o->render_config,
                 "Renderer settings (configs/render/*.yaml; default 224 x 224, 60 deg)");
  app.add_option("--format", o->format, "tsv (EnvDrop, Recurrent-VLN-BERT) or hdf5 (HAMT, DUET)")
      ->required();
  app.add_option("--threads", o->threads,
                 "Worker threads (0: all cores; the features do not depend on it)")
      ->default_val(1)
      ->check(threadCount());
  app.add_flag("--quiet", o->quiet, "No progress bar");
  app.add_option("--out", o->out, "The feature file to write (replaces only a feature file)")
      ->required();
  app.footer(
      "Writes the 36 views' features of every node of every world (docs/features.md): view\n"
      "index = 12 * elevation level + heading step, elevations -30, 0, +30 deg, headings\n"
      "0..330 deg from +y clockwise, world-fixed. tsv: one line per node, scanId, viewpointId,\n"
      "image_w, image_h, vfov, base64 of the 36 x D float32 array (little-endian). hdf5: one\n"
      "(36, D) float32 dataset per node, named <scan>_<viewpoint>. The values are those the\n"
      "built-in agents observe rendered at the same camera.");
  return [o] {
    const bridge::FeatureFormat format = bridge::parseFeatureFormat(o->format, "--format");
    if (format == bridge::FeatureFormat::kHdf5 && !bridge::hdf5Supported()) {
      throw InputError("--format", "",
                       "hdf5: this navbridge was built without HDF5 (apt-get install "
                       "libhdf5-dev and reconfigure); --format tsv works");
    }
    bridge::FeatureExportConfig config;
    config.at = bridge::parseFeatureCamera(o->at, "--at");
    if (config.at == bridge::FeatureCamera::kBody) {
      if (o->robot.empty()) {
        throw InputError("--at", "", "body needs --robot (the body whose camera height is used)");
      }
      config.camera_height_m = sim::loadBodySpec(o->robot).camera_height_m;
    } else if (!o->robot.empty()) {
      throw InputError("--robot", "",
                       "is used with --at body only (--at node renders at the "
                       "graph's camera)");
    }
    if (!o->render_config.empty()) {
      config.observation.render = sim::loadRenderConfig(o->render_config);
    }
    sim::validateRenderConfig(config.observation.render,
                              o->render_config.empty() ? "render config" : o->render_config);
    config.observation.features = o->extractor;
    config.threads = o->threads;
    bridge::FeatureFileInfo info;
    info.size = bridge::makeFeatureExtractor(o->extractor, "--extractor")->size();
    info.image_w = config.observation.render.width;
    info.image_h = config.observation.render.height;
    info.vfov_deg = config.observation.render.vfov_deg;
    info.extractor = o->extractor;
    info.at = bridge::featureCameraName(config.at);

    // Every world's graph first (no meshes): bad input and repeated scans fail before any
    // rendering, and the progress bar knows its total.
    std::map<std::string, std::string> scan_dirs;
    std::size_t total = 0;
    for (const std::string& dir : o->worlds) {
      bridge::WorldLoadOptions graph_only;
      graph_only.load_mesh = false;
      const bridge::World w = bridge::loadWorld(dir, graph_only);
      const auto [it, fresh] = scan_dirs.emplace(w.name(), dir);
      if (!fresh) {
        throw InputError("--world", "",
                         fmt::format("{} and {} are both scan {}: give each scan once", it->second,
                                     dir, w.name()));
      }
      total += static_cast<std::size_t>(w.graph->size());
    }
    checkReplaceable(o->out, "--out",
                     fmt::format("a {} feature file", bridge::featureFormatName(format)),
                     [format](const std::string& p) { return bridge::isFeatureFile(format, p); });

    const auto start = std::chrono::steady_clock::now();
    ProgressBar bar(total, "nodes", o->quiet);
    auto writer = bridge::makeFeatureWriter(format, o->out, info);
    std::size_t before = 0;
    for (const std::string& dir : o->worlds) {
      const bridge::World world = bridge::loadWorld(dir);
      const auto nodes = bridge::exportWorldFeatures(
          world, config, [&](std::size_t done) { bar.update(before + done); });
      for (const bridge::NodeFeatures& node : nodes) writer->add(node);
      before += nodes.size();
    }
    writer->close();
    bar.finish();
    // Wall-clock time, for the user only: it is never written into the file.
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "%zu nodes of %zu world(s), 36 x %d %s features at the %s camera (%dx%d, %g deg), "
        "written to %s (%s) in %.1f s (%.0f ms a node)\n",
        total, o->worlds.size(), info.size, o->extractor.c_str(), info.at.c_str(), info.image_w,
        info.image_h, info.vfov_deg, o->out.c_str(), bridge::featureFormatName(format), seconds,
        total ? 1000.0 * seconds / static_cast<double>(total) : 0.0);
    return 0;
  };
}

}  // namespace navbridge::tools
