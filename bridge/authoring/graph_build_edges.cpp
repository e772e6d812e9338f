// Pair scores, the edge rule with its spanning tree, and the fit against reference edges
// (steps 3 and 4 of docs/build-graph.md's method, and `navbridge graph-fit`).

#include "bridge/authoring/graph_build.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <queue>
#include <tuple>
#include <unordered_set>
#include <utility>
#include <vector>

#include "bridge/authoring/graph_build_internal.h"
#include "sim/core/error.h"

namespace navbridge::bridge {
namespace {

using graph_build_internal::kInf;
using graph_build_internal::kInfF;
using graph_build_internal::parallelFor;
using graph_build_internal::UnionFind;

}  // namespace

// ---------------------------------------------------------------------------------------------
// Scores

double SightClearanceProbability::probability(const EdgePairContext& pair,
                                              const sim::CollisionWorld& world) const {
  if (!pair.straight_walkable) return 0.0;
  if (!world.lineOfSight(pair.camera_i, pair.camera_j)) return 0.0;
  return std::min(1.0, pair.straight_clearance_m / clearance_ref_m_);
}

std::vector<PairScore> scorePairs(const WalkableGrid& grid, const sim::CollisionWorld& world,
                                  const std::vector<Eigen::Vector3d>& cameras,
                                  const std::vector<int>& cells, const EdgeProbability& source,
                                  const GraphBuildConfig& config,
                                  const GraphBuildProgress& progress) {
  const std::size_t n = cameras.size();
  NAVBRIDGE_CHECK(cells.size() == n, "scorePairs: one cell per camera");
  const double reach_m = kGeodesicRatioCap * config.max_edge_m;
  std::vector<std::vector<PairScore>> rows(n);
  struct Scratch {
    std::vector<float> dist;
    std::vector<int> touched;
  };
  std::mutex scratch_mutex;
  std::vector<std::unique_ptr<Scratch>> pool;

  parallelFor(n, config.threads, "geodesics", progress, [&](std::size_t i) {
    std::unique_ptr<Scratch> scratch;
    {
      std::lock_guard<std::mutex> lock(scratch_mutex);
      if (!pool.empty()) {
        scratch = std::move(pool.back());
        pool.pop_back();
      }
    }
    if (!scratch) {
      scratch = std::make_unique<Scratch>();
      scratch->dist.assign(grid.cells().size(), kInfF);
    }
    std::vector<int> targets;
    for (std::size_t j = i + 1; j < n; ++j) {
      if ((cameras[j] - cameras[i]).norm() <= reach_m) targets.push_back(static_cast<int>(j));
    }
    const int src = cells[i];
    // Dijkstra from node i's cell, bounded by reach_m, until every target cell is settled.
    if (src >= 0 && !targets.empty()) {
      std::unordered_set<int> pending;
      for (int j : targets) {
        if (cells[static_cast<std::size_t>(j)] >= 0)
          pending.insert(cells[static_cast<std::size_t>(j)]);
      }
      using Item = std::pair<float, int>;
      std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
      std::vector<float>& dist = scratch->dist;
      dist[static_cast<std::size_t>(src)] = 0.0f;
      scratch->touched.push_back(src);
      queue.emplace(0.0f, src);
      while (!queue.empty() && !pending.empty()) {
        const auto [d, u] = queue.top();
        queue.pop();
        if (d > dist[static_cast<std::size_t>(u)]) continue;
        pending.erase(u);
        const WalkableGrid::Cell& cu = grid.cell(u);
        for (int k = 0; k < 8; ++k) {
          const int v = cu.next[static_cast<std::size_t>(k)];
          if (v < 0) continue;
          const double h = grid.cellSize() * (k % 2 ? std::sqrt(2.0) : 1.0);
          const double dz = grid.cell(v).z - cu.z;
          const float nd = d + static_cast<float>(std::sqrt(h * h + dz * dz));
          if (nd <= reach_m && nd < dist[static_cast<std::size_t>(v)]) {
            if (dist[static_cast<std::size_t>(v)] == kInfF) scratch->touched.push_back(v);
            dist[static_cast<std::size_t>(v)] = nd;
            queue.emplace(nd, v);
          }
        }
      }
    }
    for (int j : targets) {
      PairScore ps;
      ps.i = static_cast<int>(i);
      ps.j = j;
      ps.s_m = (cameras[static_cast<std::size_t>(j)] - cameras[i]).norm();
      ps.dz_m = std::abs(cameras[static_cast<std::size_t>(j)].z() - cameras[i].z());
      ps.g_m = kInf;
      EdgePairContext ctx;
      ctx.i = ps.i;
      ctx.j = j;
      ctx.camera_i = cameras[i];
      ctx.camera_j = cameras[static_cast<std::size_t>(j)];
      ctx.s_m = ps.s_m;
      const int dst = cells[static_cast<std::size_t>(j)];
      if (src >= 0 && dst >= 0) {
        double clearance = 0.0;
        if (grid.walkStraight(src, dst, &clearance)) {
          ctx.straight_walkable = true;
          ctx.straight_clearance_m = clearance;
          ps.straight_clearance_m = clearance;
          ps.g_m = (grid.floorPoint(dst) - grid.floorPoint(src)).norm();
        } else {
          const float d = scratch->dist[static_cast<std::size_t>(dst)];
          if (d != kInfF) ps.g_m = d;
        }
        if (ps.g_m > kGeodesicRatioCap * std::max(ps.s_m, 1e-9) || ps.g_m > reach_m) ps.g_m = kInf;
      }
      ctx.g_m = ps.g_m;
      ps.p = std::clamp(source.probability(ctx, world), 0.0, 1.0);
      rows[i].push_back(ps);
    }
    for (int c : scratch->touched) scratch->dist[static_cast<std::size_t>(c)] = kInfF;
    scratch->touched.clear();
    std::lock_guard<std::mutex> lock(scratch_mutex);
    pool.push_back(std::move(scratch));
  });
  std::vector<PairScore> out;
  for (auto& row : rows) out.insert(out.end(), row.begin(), row.end());
  return out;
}

double ruleWeight(const PairScore& pair, double lambda_d, double lambda_p) {
  const double ratio = pair.s_m > 0.0 ? pair.g_m / pair.s_m : 1.0;
  return lambda_d * ratio - lambda_p * pair.p;
}

bool ruleEdge(const PairScore& pair, double lambda_d, double lambda_p, const GraphBuildConfig& c) {
  return std::isfinite(pair.g_m) && ruleWeight(pair, lambda_d, lambda_p) <= 1.0 &&
         pair.s_m <= c.max_edge_m && pair.dz_m <= c.max_dz_m;
}

EdgeSelection selectEdges(int n, const std::vector<PairScore>& pairs, double lambda_d,
                          double lambda_p, const GraphBuildConfig& config) {
  EdgeSelection out;
  std::vector<char> chosen(pairs.size(), 0);
  std::vector<std::size_t> tree;
  std::vector<std::size_t> far;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PairScore& p = pairs[k];
    if (ruleEdge(p, lambda_d, lambda_p, config)) {
      chosen[k] = 1;
      ++out.rule_edges;
    }
    if (!std::isfinite(p.g_m) || p.dz_m > config.max_dz_m) continue;
    (p.s_m <= config.max_edge_m ? tree : far).push_back(k);
  }
  const auto weight = [&](std::size_t k) { return ruleWeight(pairs[k], lambda_d, lambda_p); };
  std::sort(tree.begin(), tree.end(), [&](std::size_t a, std::size_t b) {
    return std::make_tuple(weight(a), pairs[a].s_m, a) <
           std::make_tuple(weight(b), pairs[b].s_m, b);
  });
  std::sort(far.begin(), far.end(), [&](std::size_t a, std::size_t b) {
    return std::make_tuple(pairs[a].g_m, a) < std::make_tuple(pairs[b].g_m, b);
  });
  UnionFind uf(n);
  for (std::size_t k : tree) {
    if (uf.unite(pairs[k].i, pairs[k].j) && !chosen[k]) {
      chosen[k] = 1;
      ++out.mst_added;
    }
  }
  for (std::size_t k : far) {
    if (uf.unite(pairs[k].i, pairs[k].j)) {
      chosen[k] = 1;
      ++out.bridge_added;
    }
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (chosen[k]) out.edges.emplace_back(pairs[k].i, pairs[k].j);
  }
  std::sort(out.edges.begin(), out.edges.end());
  // Components of the chosen edges: the largest gets id 0, the rest in order of first node.
  UnionFind cc(n);
  for (const auto& [a, b] : out.edges) cc.unite(a, b);
  std::map<int, int> size;
  for (int v = 0; v < n; ++v) ++size[cc.find(v)];
  int largest = -1;
  for (const auto& [root, count] : size) {
    if (largest < 0 || count > size[largest]) largest = root;
  }
  std::map<int, int> id;
  if (largest >= 0) id[largest] = 0;
  out.component.assign(static_cast<std::size_t>(n), -1);
  for (int v = 0; v < n; ++v) {
    const int root = cc.find(v);
    const auto it = id.find(root);
    const int c = it != id.end() ? it->second : (id[root] = static_cast<int>(id.size()));
    out.component[static_cast<std::size_t>(v)] = c;
  }
  out.components = static_cast<int>(id.size());
  return out;
}

// ---------------------------------------------------------------------------------------------
// Fit

double EdgeFit::precision() const {
  const long long d = true_positive + false_positive;
  return d == 0 ? 0.0 : static_cast<double>(true_positive) / static_cast<double>(d);
}
double EdgeFit::recall() const {
  const long long d = true_positive + false_negative;
  return d == 0 ? 0.0 : static_cast<double>(true_positive) / static_cast<double>(d);
}
double EdgeFit::f1() const {
  const double p = precision();
  const double r = recall();
  return p + r == 0.0 ? 0.0 : 2.0 * p * r / (p + r);
}
EdgeFit& EdgeFit::operator+=(const EdgeFit& o) {
  true_positive += o.true_positive;
  false_positive += o.false_positive;
  false_negative += o.false_negative;
  return *this;
}

EdgeFit compareEdges(const std::vector<std::pair<int, int>>& predicted,
                     const std::vector<std::pair<int, int>>& reference) {
  std::vector<std::pair<int, int>> a = predicted;
  std::vector<std::pair<int, int>> b = reference;
  std::sort(a.begin(), a.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  std::sort(b.begin(), b.end());
  b.erase(std::unique(b.begin(), b.end()), b.end());
  std::vector<std::pair<int, int>> common;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
  EdgeFit f;
  f.true_positive = static_cast<long long>(common.size());
  f.false_positive = static_cast<long long>(a.size() - common.size());
  f.false_negative = static_cast<long long>(b.size() - common.size());
  return f;
}

}  // namespace navbridge::bridge
