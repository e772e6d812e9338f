// navbridge graph-fit: grid-search the edge rule's weights against worlds' own graphs, as the
// MARVAL paper set lambda_d and lambda_p against Matterport3D's (docs/build-graph.md).

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "bridge/authoring/graph_build.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/core/error.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {
namespace {

// "LO:HI:STEP" -> LO, LO + STEP, ... <= HI (+ a hair), or "V" -> {V}.
std::vector<double> parseGrid(const std::string& text, const std::string& option) {
  const auto fail = [&] {
    throw InputError(
        option, "",
        "expected LO:HI:STEP (for example 0.8:2.0:0.1) or a number, got '" + text + "'");
  };
  std::vector<double> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t colon = text.find(':', start);
    const std::string part = text.substr(start, colon == std::string::npos ? colon : colon - start);
    try {
      std::size_t used = 0;
      parts.push_back(std::stod(part, &used));
      if (used != part.size() || !std::isfinite(parts.back())) fail();
    } catch (const std::logic_error&) {
      fail();
    }
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  if (parts.size() == 1) return parts;
  if (parts.size() != 3 || parts[2] <= 0.0 || parts[1] < parts[0]) fail();
  std::vector<double> out;
  const int n = static_cast<int>(std::floor((parts[1] - parts[0]) / parts[2] + 1e-9));
  if (n > 10000) fail();
  for (int k = 0; k <= n; ++k) out.push_back(std::round((parts[0] + k * parts[2]) * 1e9) / 1e9);
  return out;
}

struct WorldPairs {
  std::string name;
  int nodes = 0;
  int unplaced = 0;  // nodes on no walkable cell of the body
  std::vector<bridge::PairScore> pairs;
  std::vector<std::pair<int, int>> reference;
};

}  // namespace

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
    const std::vector<double> grid_d = parseGrid(o->lambda_d, "--grid-lambda-d");
    const std::vector<double> grid_p = parseGrid(o->lambda_p, "--grid-lambda-p");
    const sim::BodySpec body = sim::loadBodySpec(o->robot);
    o->config.largest_region_only = false;
    bridge::validateGraphBuildConfig(o->config, "graph-fit");
    std::vector<WorldPairs> data;
    for (const std::string& dir : o->worlds) {
      const bridge::World world = bridge::loadWorld(dir);
      const sim::CollisionWorld cw(*world.scene);
      const bridge::WalkableGrid grid(*world.scene, cw, body, o->config);
      WorldPairs w;
      w.name = world.name();
      const bridge::NavGraph& g = *world.graph;
      std::vector<int> index(static_cast<std::size_t>(g.size()), -1);
      std::vector<Eigen::Vector3d> cameras;
      std::vector<int> cells;
      for (int k = 0; k < g.size(); ++k) {
        if (!g.included(k)) continue;
        index[static_cast<std::size_t>(k)] = static_cast<int>(cameras.size());
        cameras.push_back(g.position(k));
        const int c = grid.nearestWalkable(g.floorPoint(k), 0.5, 0.3);
        if (c < 0) ++w.unplaced;
        cells.push_back(c);
      }
      w.nodes = static_cast<int>(cameras.size());
      for (int a = 0; a < g.size(); ++a) {
        for (int b : g.neighbours(a)) {
          const int ia = index[static_cast<std::size_t>(a)];
          const int ib = index[static_cast<std::size_t>(b)];
          if (ia >= 0 && ib >= 0 && ia < ib) w.reference.emplace_back(ia, ib);
        }
      }
      const bridge::SightClearanceProbability source(o->config.clearance_ref_m);
      w.pairs = bridge::scorePairs(grid, cw, cameras, cells, source, o->config);
      std::printf(
          "%s: %d nodes (%d on no walkable cell of %s), %zu reference edges, %zu scored "
          "pairs\n",
          w.name.c_str(), w.nodes, w.unplaced, body.name.c_str(), w.reference.size(),
          w.pairs.size());
      data.push_back(std::move(w));
    }
    struct Point {
      double ld, lp;
      bridge::EdgeFit fit;
    };
    std::vector<Point> points;
    for (double ld : grid_d) {
      for (double lp : grid_p) {
        Point pt{ld, lp, {}};
        for (const WorldPairs& w : data) {
          const bridge::EdgeSelection sel =
              bridge::selectEdges(w.nodes, w.pairs, ld, lp, o->config);
          pt.fit += bridge::compareEdges(sel.edges, w.reference);
        }
        points.push_back(pt);
      }
    }
    // Best F1; ties: the smaller lambda_d, then the smaller lambda_p (grid order).
    std::size_t best = 0;
    for (std::size_t k = 1; k < points.size(); ++k) {
      if (points[k].fit.f1() > points[best].fit.f1() + 1e-12) best = k;
    }
    if (!o->out.empty()) {
      std::ofstream out(o->out, std::ios::binary | std::ios::trunc);
      if (!out) throw InputError(o->out, "", "cannot open the file for writing");
      for (const Point& p : points) {
        out << fmt::format(
            "{{\"lambda_d\":{},\"lambda_p\":{},\"precision\":{:.6f},\"recall\":{:.6f},\"f1\":{:.6f}"
            ","
            "\"tp\":{},\"fp\":{},\"fn\":{}}}\n",
            p.ld, p.lp, p.fit.precision(), p.fit.recall(), p.fit.f1(), p.fit.true_positive,
            p.fit.false_positive, p.fit.false_negative);
      }
      if (!out) throw InputError(o->out, "", "cannot write the file");
    }
    const Point& b = points[best];
    std::printf(
        "%zu grid points over %zu world(s); best lambda_d %g, lambda_p %g: precision "
        "%.3f, recall %.3f, F1 %.3f (tp %lld, fp %lld, fn %lld)\n",
        points.size(), data.size(), b.ld, b.lp, b.fit.precision(), b.fit.recall(), b.fit.f1(),
        b.fit.true_positive, b.fit.false_positive, b.fit.false_negative);
    for (const WorldPairs& w : data) {
      const bridge::EdgeSelection sel =
          bridge::selectEdges(w.nodes, w.pairs, b.ld, b.lp, o->config);
      const bridge::EdgeFit f = bridge::compareEdges(sel.edges, w.reference);
      std::printf("  %-20s precision %.3f, recall %.3f, F1 %.3f\n", w.name.c_str(), f.precision(),
                  f.recall(), f.f1());
    }
    return 0;
  };
}

}  // namespace navbridge::tools
