#include "bridge/authoring/graph_fit.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "bridge/world/world.h"
#include "sim/collision.h"
#include "sim/core/error.h"

namespace navbridge::bridge {

std::vector<double> parseGridSpec(const std::string& text, const std::string& option) {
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
  // Compared as a double: a step count beyond int's range must not wrap into a small one.
  const double steps = std::floor((parts[1] - parts[0]) / parts[2] + 1e-9);
  if (!(steps <= 10000.0)) fail();
  const int n = static_cast<int>(steps);
  std::vector<double> out;
  for (int k = 0; k <= n; ++k) out.push_back(std::round((parts[0] + k * parts[2]) * 1e9) / 1e9);
  return out;
}

FitWorld scoreFitWorld(const std::string& name, const sim::Scene& scene, const NavGraph& graph,
                       const sim::BodySpec& body, const GraphBuildConfig& config) {
  validateGraphBuildConfig(config, "graph-fit");
  // As buildGraph: a walkable grid beyond 25 million cells would exhaust memory.
  const Eigen::AlignedBox3d& box = scene.bounds;
  if (!box.isEmpty()) {
    const double cells = std::ceil((box.max().x() - box.min().x()) / config.cell_m) *
                         std::ceil((box.max().y() - box.min().y()) / config.cell_m);
    if (!(cells <= 25e6)) {
      throw InputError(scene.source, "",
                       fmt::format("the walkable grid would have {:.0f} cells at --cell {} m, more "
                                   "than the limit of 25000000; use a coarser --cell",
                                   cells, config.cell_m));
    }
  }
  GraphBuildConfig c = config;
  c.largest_region_only = false;
  const sim::CollisionWorld cw(scene);
  const WalkableGrid grid(scene, cw, body, c);
  FitWorld w;
  w.name = name;
  const NavGraph& g = graph;
  std::vector<int> index(static_cast<std::size_t>(g.size()), -1);
  std::vector<Eigen::Vector3d> cameras;
  std::vector<int> cells;
  for (int k = 0; k < g.size(); ++k) {
    if (!g.included(k)) continue;
    index[static_cast<std::size_t>(k)] = static_cast<int>(cameras.size());
    cameras.push_back(g.position(k));
    const int cell = grid.nearestWalkable(g.floorPoint(k), 0.5, 0.3);
    if (cell < 0) ++w.unplaced;
    cells.push_back(cell);
  }
  w.nodes = static_cast<int>(cameras.size());
  for (int a = 0; a < g.size(); ++a) {
    for (int b : g.neighbours(a)) {
      const int ia = index[static_cast<std::size_t>(a)];
      const int ib = index[static_cast<std::size_t>(b)];
      if (ia >= 0 && ib >= 0 && ia < ib) w.reference.emplace_back(ia, ib);
    }
  }
  const SightClearanceProbability source(c.clearance_ref_m);
  w.pairs = scorePairs(grid, cw, cameras, cells, source, c);
  return w;
}

FitWorld loadFitWorld(const std::string& dir, const sim::BodySpec& body,
                      const GraphBuildConfig& config) {
  const World world = loadWorld(dir);
  return scoreFitWorld(world.name(), *world.scene, *world.graph, body, config);
}

GraphFitResult fitEdgeRule(const std::vector<FitWorld>& worlds, const std::vector<double>& grid_d,
                           const std::vector<double>& grid_p, const GraphBuildConfig& config) {
  NAVBRIDGE_CHECK(!grid_d.empty() && !grid_p.empty(), "the grid of graph-fit is empty");
  GraphFitResult out;
  for (double ld : grid_d) {
    for (double lp : grid_p) {
      GraphFitPoint pt{ld, lp, {}};
      for (const FitWorld& w : worlds) {
        const EdgeSelection sel = selectEdges(w.nodes, w.pairs, ld, lp, config);
        pt.fit += compareEdges(sel.edges, w.reference);
      }
      out.points.push_back(pt);
    }
  }
  // Best F1; ties: the smaller lambda_d, then the smaller lambda_p (grid order).
  for (std::size_t k = 1; k < out.points.size(); ++k) {
    if (out.points[k].fit.f1() > out.points[out.best].fit.f1() + 1e-12) out.best = k;
  }
  const GraphFitPoint& b = out.points[out.best];
  for (const FitWorld& w : worlds) {
    const EdgeSelection sel = selectEdges(w.nodes, w.pairs, b.lambda_d, b.lambda_p, config);
    out.best_world_fits.push_back(compareEdges(sel.edges, w.reference));
  }
  return out;
}

void writeGraphFitJsonl(const GraphFitResult& result, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot open the file for writing");
  for (const GraphFitPoint& p : result.points) {
    out << fmt::format(
        "{{\"lambda_d\":{},\"lambda_p\":{},\"precision\":{:.6f},\"recall\":{:.6f},\"f1\":{:.6f},"
        "\"tp\":{},\"fp\":{},\"fn\":{}}}\n",
        p.lambda_d, p.lambda_p, p.fit.precision(), p.fit.recall(), p.fit.f1(), p.fit.true_positive,
        p.fit.false_positive, p.fit.false_negative);
  }
  if (!out) throw InputError(path, "", "cannot write the file");
}

}  // namespace navbridge::bridge
