// navbridge build-graph: a navigation graph for any mesh and body by the MARVAL paper's Gibson
// rule (docs/build-graph.md).

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "bridge/authoring/graph_build.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/report/map.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/core/error.h"
#include "sim/core/progress.h"
#include "sim/scene.h"
#include "tools/navbridge/build_graph_options.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/output_file.h"

namespace navbridge::tools {

// The shared progress bar (sim/core/progress.h), one bar per stage of the build.
class GraphProgressBar {
 public:
  explicit GraphProgressBar(bool quiet) : quiet_(quiet) {}
  void update(const char* stage, std::size_t done, std::size_t total) {
    if (!bar_ || stage_ != stage) {
      if (bar_) bar_->finish();
      stage_ = stage;
      bar_ = std::make_unique<ProgressBar>(total, stage_, quiet_);
    }
    bar_->setTotal(total);
    bar_->update(done);
  }
  void finish() {
    if (bar_) bar_->finish();
  }
  bridge::GraphBuildProgress callback() {
    return [this](const char* stage, std::size_t done, std::size_t total) {
      update(stage, done, total);
    };
  }

 private:
  bool quiet_;
  std::string stage_;
  std::unique_ptr<ProgressBar> bar_;
};

void addGraphBuildOptions(CLI::App& app, GraphBuildCliOptions& o) {
  app.add_option("--robot", o.robot, "Robot body (configs/robots/*.yaml)")->required();
  app.add_option("--spacing", o.config.spacing_m,
                 "Least horizontal distance between panoramas, m (Poisson-disk radius)")
      ->default_val(o.config.spacing_m);
  app.add_option("--node-clearance", o.config.node_clearance_m,
                 "Panoramas only where the body has this much clearance to spare, m")
      ->default_val(o.config.node_clearance_m);
  app.add_option("--arrival-tolerance", o.config.arrival_tolerance_m,
                 "Panoramas only where the body finds floor at every pose this close, m (where "
                 "a driven body arrives: the controller's goal_tolerance_m)")
      ->default_val(o.config.arrival_tolerance_m);
  app.add_option("--lambda-d", o.config.lambda_d, "Weight of g/s in the edge rule")
      ->default_val(o.config.lambda_d);
  app.add_option("--lambda-p", o.config.lambda_p, "Weight of p in the edge rule")
      ->default_val(o.config.lambda_p);
  app.add_option("--seed", o.config.seed, "Seed of the panorama sampling and the ids")
      ->default_val(o.config.seed)
      ->check(seedDigits());
  app.add_option("--cell", o.config.cell_m, "Walkable-grid cell size, m")
      ->default_val(o.config.cell_m);
  app.add_option("--body-margin", o.config.body_margin_m,
                 "Grow the body's radius by this much for the walkable floor, m")
      ->default_val(o.config.body_margin_m);
  app.add_option("--threads", o.config.threads,
                 "Worker threads (0: all cores; results do not depend on it)")
      ->default_val(1);
  app.add_flag(
      "--no-verify", o.no_verify,
      "Do not check the chosen edges with the planner (faster; edges may be unexecutable)");
  app.add_flag("--quiet", o.quiet, "No progress bar");
}

BuiltSceneGraph buildSceneGraph(const std::string& scene_path, const std::string& up,
                                const GraphBuildCliOptions& o) {
  sim::SceneLoadOptions load;
  load.up_axis = sim::parseUpAxis(up, "--up", "");
  const sim::BodySpec body = sim::loadBodySpec(o.robot);
  bridge::validateGraphBuildConfig(o.config, "build-graph");
  bridge::GraphBuildConfig config = o.config;
  config.verify_edges = !o.no_verify;
  BuiltSceneGraph out;
  out.body = body;
  out.scene = std::make_unique<sim::Scene>(sim::loadScene(scene_path, load));
  out.world = std::make_unique<sim::CollisionWorld>(*out.scene);
  GraphProgressBar bar(o.quiet);
  out.graph = bridge::buildGraph(*out.scene, *out.world, body, config, nullptr, bar.callback());
  bar.finish();
  return out;
}

// Dropped regions listed one by one in the summary and numbered on the map.
constexpr std::size_t kRegionsListed = 10;

std::string graphSummary(const bridge::BuiltGraph& g) {
  const bridge::BuiltGraphStats& s = g.stats;
  std::string regions;
  const std::size_t shown = std::min<std::size_t>(g.dropped_regions.size(), kRegionsListed);
  for (std::size_t i = 0; i < shown; ++i) {
    const bridge::DroppedRegion& r = g.dropped_regions[i];
    regions += fmt::format(
        "\n  dropped region {}: {:.2f} m2 around ({:.2f}, {:.2f}, {:.2f}), x {:.2f}..{:.2f}, "
        "y {:.2f}..{:.2f}",
        i + 1, r.area_m2, r.centroid_W.x(), r.centroid_W.y(), r.centroid_W.z(), r.min_W.x(),
        r.max_W.x(), r.min_W.y(), r.max_W.y());
  }
  if (g.dropped_regions.size() > shown) {
    double rest = 0.0;
    for (std::size_t i = shown; i < g.dropped_regions.size(); ++i)
      rest += g.dropped_regions[i].area_m2;
    regions += fmt::format("\n  and {} smaller region(s), {:.2f} m2 in all",
                           g.dropped_regions.size() - shown, rest);
  }
  return regions.insert(
      0,
      fmt::format(
          "{} nodes, {} edges, {} component(s); edge length mean {:.2f} m, median {:.2f} m; degree "
          "mean {:.2f}, median {:.1f}, min {}, max {}\n"
          "walkable floor {:.1f} m2 ({:.1f} m2 in smaller regions dropped); rule edges {}, "
          "spanning "
          "tree added {}, joining links {}; {} pair(s) the planner cannot execute excluded; {} "
          "sampled position(s) without floor for an arriving body skipped; {} sampled "
          "node(s) outside the largest component dropped",
          s.nodes, s.edges, s.components, s.mean_edge_m, s.median_edge_m, s.mean_degree,
          s.median_degree, s.min_degree, s.max_degree, g.walkable_area_m2, g.dropped_area_m2,
          g.selection.rule_edges, g.selection.mst_added, g.selection.bridge_added,
          g.unexecutable_dropped, g.unsupported_rejected, g.sampled_nodes - s.nodes));
}

namespace {

// The map of a built graph: the scene sliced for the body, the graph, and each walkable region
// the build dropped shaded and numbered as in the summary (docs/build-graph.md).
void writeBuildMap(const BuiltSceneGraph& built, const std::string& scene_path,
                   const std::string& png_path) {
  bridge::World world;
  world.dir = scene_path;
  world.spec.name = std::filesystem::path(scene_path).stem().string();
  world.scene = *built.scene;
  world.graph =
      std::make_shared<const bridge::NavGraph>(world.spec.name, built.graph.records, scene_path);
  bridge::MapOptions options = bridge::MapOptions::fromBody(built.body);
  options.title =
      fmt::format("{}: graph for {}, walkable regions dropped", world.spec.name, built.body.name);
  bridge::TopDownMap map(world, options);
  const auto& regions = built.graph.dropped_regions;
  for (std::size_t i = 0; i < regions.size(); ++i) {
    const bridge::DroppedRegion& r = regions[i];
    map.drawCells(r.cells_W, r.cell_m, bridge::map_colours::kDroppedFloor,
                  i < kRegionsListed ? fmt::format("{}: {:.2f} m2", i + 1, r.area_m2) : "",
                  "walkable floor dropped (region: area)");
  }
  map.drawGraph(*world.graph);
  map.addNote(fmt::format("walkable floor kept {:.1f} m2", built.graph.walkable_area_m2));
  map.addNote(fmt::format("dropped {:.1f} m2 in {} region(s)", built.graph.dropped_area_m2,
                          regions.size()));
  map.writePng(png_path);
}

}  // namespace

Command addBuildGraph(CLI::App& app) {
  struct Options {
    GraphBuildCliOptions build;
    std::string scene;
    std::string up = "z";
    std::string out;
    std::string map;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--scene", o->scene, "Scene mesh (GLB/glTF, OBJ, PLY: anything assimp reads)")
      ->required();
  app.add_option("--up", o->up, "The mesh file's up axis: z or y (glTF)")->default_val("z");
  addGraphBuildOptions(app, o->build);
  app.add_option("--out", o->out, "Connectivity JSON to write (Matterport3D format)")->required();
  app.add_option("--map", o->map,
                 "Also write a top-down map (PNG): the graph and the walkable regions dropped, "
                 "numbered with their area");
  app.footer(
      "Walkable floor from downward rays and the body's clearance, panoramas by seeded\n"
      "Poisson-disk sampling at the body's camera height, and an edge (i, j) iff\n"
      "  lambda_d * g/s - lambda_p * p <= 1  and  s <= 3.5 m  and  |z_i - z_j| <= 3 m\n"
      "(g geodesic, s straight distance, p line of sight and clearance), OR the minimum\n"
      "spanning tree of the first term, as MARVAL built its Gibson graphs. The same inputs and\n"
      "seed give the same bytes. See docs/build-graph.md.");
  return [o] {
    const auto is_graph = [](const std::string& path) {
      return bridge::loadConnectivityFile(path) != nullptr;
    };
    checkReplaceable(o->out, "--out", "a connectivity file", is_graph);
    if (!o->map.empty()) checkReplaceable(o->map, "--map", "a PNG image", isPngFile);
    const BuiltSceneGraph built = buildSceneGraph(o->scene, o->up, o->build);
    const std::string text = bridge::writeConnectivity(built.graph.records);
    std::ofstream out(o->out, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(o->out, "", "cannot open the file for writing");
    out << text;
    if (!out) throw InputError(o->out, "", "cannot write the file");
    std::printf("wrote %s: %s\n", o->out.c_str(), graphSummary(built.graph).c_str());
    if (!o->map.empty()) {
      writeBuildMap(built, o->scene, o->map);
      std::printf("wrote %s\n", o->map.c_str());
    }
    return 0;
  };
}

}  // namespace navbridge::tools
