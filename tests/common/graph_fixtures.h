#pragma once

// Small hand-made navigation graphs for tests.

#include <fmt/format.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "bridge/graph/nav_graph.h"

namespace navbridge::testing {

/// A 32-hex-character viewpoint id for node i ("00000000000000000000000000000007").
inline std::string vpId(int i) { return fmt::format("{:032x}", i); }

/// Records for camera positions `p` (z-up metres), undirected `edges`, and the indices in
/// `excluded` marked not included. Every node sees every other; camera height 1.5 m.
inline std::vector<bridge::ViewpointRecord> makeRecords(
    const std::vector<Eigen::Vector3d>& p, const std::vector<std::pair<int, int>>& edges,
    const std::vector<int>& excluded = {}) {
  const std::size_t n = p.size();
  std::vector<bridge::ViewpointRecord> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    r[i].image_id = vpId(static_cast<int>(i));
    r[i].pose = {1, 0, 0, p[i].x(), 0, 1, 0, p[i].y(), 0, 0, 1, p[i].z(), 0, 0, 0, 1};
    r[i].visible.assign(n, true);
    r[i].visible[i] = false;
    r[i].unobstructed.assign(n, false);
    r[i].height = 1.5;
  }
  for (auto [a, b] : edges) {
    r[static_cast<std::size_t>(a)].unobstructed[static_cast<std::size_t>(b)] = true;
    r[static_cast<std::size_t>(b)].unobstructed[static_cast<std::size_t>(a)] = true;
  }
  for (int e : excluded) r[static_cast<std::size_t>(e)].included = false;
  return r;
}

inline std::unique_ptr<bridge::NavGraph> makeGraph(const std::string& scan,
                                                   const std::vector<Eigen::Vector3d>& p,
                                                   const std::vector<std::pair<int, int>>& edges,
                                                   const std::vector<int>& excluded = {}) {
  return std::make_unique<bridge::NavGraph>(scan, makeRecords(p, edges, excluded),
                                            scan + "_connectivity.json");
}

/// The 4x3 unit grid of the R4R doctests: node (x, y) has index x + 4*y, edges join 4-neighbours.
inline std::unique_ptr<bridge::NavGraph> makeGrid4x3(const std::string& scan = "grid") {
  std::vector<Eigen::Vector3d> p;
  std::vector<std::pair<int, int>> e;
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 4; ++x) {
      p.emplace_back(x, y, 1.5);
      const int i = x + 4 * y;
      if (x < 3) e.emplace_back(i, i + 1);
      if (y < 2) e.emplace_back(i, i + 4);
    }
  }
  return makeGraph(scan, p, e);
}

}  // namespace navbridge::testing
