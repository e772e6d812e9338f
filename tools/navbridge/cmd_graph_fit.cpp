// navbridge graph-fit: grid-search the edge rule's weights against worlds' own graphs, as the
// MARVAL paper set lambda_d and lambda_p against Matterport3D's (docs/build-graph.md).

#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bridge/authoring/graph_build.h"
#include "bridge/authoring/graph_fit.h"
#include "sim/body_spec.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

Command addGraphFit(CLI::App& app) {
  struct Options {
    std::vector<std::string> worlds;
    std::string robot;
    std::string lambda_d = "0.8:2.0:0.05";
    std::string lambda_p = "0:1.5:0.05";
    bridge::GraphBuildConfig config;
    std::string out;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--world", o->worlds, "World folders (repeatable)")->required();
  app.add_option("--robot", o->robot, "Robot body (configs/robots/*.yaml)")->required();
  app.add_option("--grid-lambda-d", o->lambda_d, "lambda_d values, LO:HI:STEP or one number")
      ->default_val(o->lambda_d);
  app.add_option("--grid-lambda-p", o->lambda_p, "lambda_p values, LO:HI:STEP or one number")
      ->default_val(o->lambda_p);
  app.add_option("--cell", o->config.cell_m, "Walkable-grid cell size, m")
      ->default_val(o->config.cell_m);
  app.add_option("--threads", o->config.threads, "Worker threads (0: all cores)")->default_val(1);
  app.add_option("--out", o->out, "Write every grid point's scores here (JSON Lines)");
  app.footer(
      "Node positions are each world's own graph's; the walkable grid, g and p are computed\n"
      "for the body, and every (lambda_d, lambda_p) of the grid builds the rule-OR-MST edges.\n"
      "Precision, recall and F1 count all node pairs of every world (pooled), a pair being\n"
      "positive when the world's graph has that edge, as the MARVAL paper defines them.");
  return [o] {
    const std::vector<double> grid_d = bridge::parseGridSpec(o->lambda_d, "--grid-lambda-d");
    const std::vector<double> grid_p = bridge::parseGridSpec(o->lambda_p, "--grid-lambda-p");
    const sim::BodySpec body = sim::loadBodySpec(o->robot);
    o->config.largest_region_only = false;
    bridge::validateGraphBuildConfig(o->config, "graph-fit");
    std::vector<bridge::FitWorld> worlds;
    for (const std::string& dir : o->worlds) {
      bridge::FitWorld w = bridge::loadFitWorld(dir, body, o->config);
      std::printf(
          "%s: %d nodes (%d on no walkable cell of %s), %zu reference edges, %zu scored "
          "pairs\n",
          w.name.c_str(), w.nodes, w.unplaced, body.name.c_str(), w.reference.size(),
          w.pairs.size());
      worlds.push_back(std::move(w));
    }
    const bridge::GraphFitResult fit = bridge::fitEdgeRule(worlds, grid_d, grid_p, o->config);
    if (!o->out.empty()) bridge::writeGraphFitJsonl(fit, o->out);
    const bridge::GraphFitPoint& b = fit.points[fit.best];
    std::printf(
        "%zu grid points over %zu world(s); best lambda_d %g, lambda_p %g: precision "
        "%.3f, recall %.3f, F1 %.3f (tp %lld, fp %lld, fn %lld)\n",
        fit.points.size(), worlds.size(), b.lambda_d, b.lambda_p, b.fit.precision(), b.fit.recall(),
        b.fit.f1(), b.fit.true_positive, b.fit.false_positive, b.fit.false_negative);
    for (std::size_t k = 0; k < worlds.size(); ++k) {
      const bridge::EdgeFit& f = fit.best_world_fits[k];
      std::printf("  %-20s precision %.3f, recall %.3f, F1 %.3f\n", worlds[k].name.c_str(),
                  f.precision(), f.recall(), f.f1());
    }
    return 0;
  };
}

}  // namespace navbridge::tools
