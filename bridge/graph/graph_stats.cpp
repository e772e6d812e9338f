#include "bridge/graph/graph_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace navbridge::bridge {
namespace {

struct Samples {
  int viewpoints = 0;
  int included = 0;
  std::vector<double> edges;
  std::vector<double> degrees;
};

void collect(const NavGraph& g, Samples& s) {
  s.viewpoints += g.size();
  s.included += g.includedCount();
  for (int i = 0; i < g.size(); ++i) {
    if (!g.included(i)) continue;
    s.degrees.push_back(static_cast<double>(g.neighbours(i).size()));
    for (int j : g.neighbours(i)) {
      if (j > i) s.edges.push_back(g.straightDistance(i, j));
    }
  }
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

GraphStats finish(std::string name, Samples& s) {
  GraphStats out;
  out.name = std::move(name);
  out.viewpoints = s.viewpoints;
  out.included = s.included;
  out.edges = static_cast<int>(s.edges.size());
  out.edge_mean_m = mean(s.edges);
  out.edge_median_m = quantile(s.edges, 0.5);
  out.edge_p95_m = quantile(s.edges, 0.95);
  out.degree_mean = mean(s.degrees);
  out.degree_median = quantile(s.degrees, 0.5);
  return out;
}

}  // namespace

double quantile(std::vector<double>& values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] + (values[hi] - values[lo]) * frac;
}

GraphStats computeGraphStats(const NavGraph& graph) {
  Samples s;
  collect(graph, s);
  return finish(graph.scanId(), s);
}

GraphStats computeGraphStats(const NavGraphSet& set) {
  Samples s;
  for (const auto& id : set.scanIds()) collect(set.scan(id), s);
  return finish("all", s);
}

}  // namespace navbridge::bridge
