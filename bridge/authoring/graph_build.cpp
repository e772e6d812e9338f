#include "bridge/authoring/graph_build.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <queue>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "bridge/motion/planner.h"
#include "sim/core/error.h"
#include "sim/core/rng.h"

namespace navbridge::bridge {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();
// Direction k of the 8-neighbourhood, counter-clockwise from +x: even k orthogonal, odd diagonal.
constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};
// Nodes further apart in height than this do not exclude each other in the Poisson sampling.
constexpr double kStoreySeparationM = 1.0;
// Stream tags of the seed.
constexpr std::uint64_t kSampleStream = 1;
constexpr std::uint64_t kIdStream = 2;

unsigned threadCount(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return threads;
}

// Runs fn(k) for k in [0, n) on `threads` threads; work items are independent, so the result
// does not depend on the thread count. Progress goes through one mutex, about 200 times a run.
template <typename F>
void parallelFor(std::size_t n, unsigned threads, const char* stage,
                 const GraphBuildProgress& progress, F&& fn) {
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const std::size_t every = std::max<std::size_t>(1, n / 200);
  auto work = [&] {
    for (std::size_t k = next++; k < n; k = next++) {
      fn(k);
      const std::size_t d = ++done;
      if (progress && (d % every == 0 || d == n)) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(stage, d, n);
      }
    }
  };
  const unsigned t =
      std::min<unsigned>(threadCount(threads), static_cast<unsigned>(std::max<std::size_t>(n, 1)));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

struct Surface {
  float z;
  float nz;
};

}  // namespace

void validateGraphBuildConfig(const GraphBuildConfig& c, const std::string& source) {
  const auto positive = [&](double v, const char* field) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw InputError(source, field, fmt::format("expected a positive number, got {}", v));
    }
  };
  positive(c.cell_m, "--cell");
  positive(c.spacing_m, "--spacing");
  positive(c.max_edge_m, "--max-edge");
  positive(c.max_dz_m, "--max-dz");
  positive(c.clearance_ref_m, "--clearance-ref");
  if (!(std::isfinite(c.node_clearance_m) && c.node_clearance_m >= 0.0)) {
    throw InputError(source, "--node-clearance",
                     fmt::format("expected a number >= 0, got {}", c.node_clearance_m));
  }
  if (!(std::isfinite(c.body_margin_m) && c.body_margin_m >= 0.0)) {
    throw InputError(source, "--body-margin",
                     fmt::format("expected a number >= 0, got {}", c.body_margin_m));
  }
  if (!(std::isfinite(c.lambda_d) && c.lambda_d >= 0.0)) {
    throw InputError(source, "--lambda-d",
                     fmt::format("expected a number >= 0, got {}", c.lambda_d));
  }
  if (!(std::isfinite(c.lambda_p) && c.lambda_p >= 0.0)) {
    throw InputError(source, "--lambda-p",
                     fmt::format("expected a number >= 0, got {}", c.lambda_p));
  }
  if (c.cell_m > 0.5) {
    throw InputError(source, "--cell", fmt::format("expected at most 0.5 m, got {}", c.cell_m));
  }
}

// ---------------------------------------------------------------------------------------------
// WalkableGrid

WalkableGrid::WalkableGrid(const sim::Scene& scene, const sim::CollisionWorld& world,
                           const sim::BodySpec& body, const GraphBuildConfig& config,
                           const GraphBuildProgress& progress)
    : cell_m_(config.cell_m), step_m_(body.max_step_height_m) {
  const Eigen::AlignedBox3d& b = scene.bounds;
  if (b.isEmpty()) return;
  origin_ = b.min().head<2>();
  nx_ = std::max(1, static_cast<int>(std::ceil((b.max().x() - b.min().x()) / cell_m_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((b.max().y() - b.min().y()) / cell_m_)));
  const double top = b.max().z() + 0.5;
  const double bottom = b.min().z() - 0.5;
  const double highest_floor = b.max().z() - body.height_m;
  const float min_nz = static_cast<float>(std::cos(body.max_slope_rad));

  // 1. Every surface of every column, top down; the floor candidates among them.
  std::vector<std::vector<Surface>> columns(static_cast<std::size_t>(nx_) * ny_);
  parallelFor(
      static_cast<std::size_t>(ny_), config.threads, "floor rays", progress, [&](std::size_t iy) {
        for (int ix = 0; ix < nx_; ++ix) {
          const Eigen::Vector2d c = columnCentre(ix, static_cast<int>(iy));
          std::vector<Surface> hits;
          double from = top;
          for (int k = 0; k < config.max_layers; ++k) {
            const sim::RayHit h = world.castRay({c.x(), c.y(), from}, {c.x(), c.y(), bottom});
            if (!h.hit) break;
            hits.push_back(
                {static_cast<float>(h.p_W.z()), static_cast<float>(std::abs(h.n_W.z()))});
            from = h.p_W.z() - 1e-4;
          }
          columns[static_cast<std::size_t>(columnIndex(ix, static_cast<int>(iy)))] =
              std::move(hits);
        }
      });
  const auto floorsOf = [&](const std::vector<Surface>& hits, bool roofs) {
    std::vector<Surface> floors;
    for (std::size_t k = 0; k < hits.size(); ++k) {
      const double z = hits[k].z;
      const double above = k == 0 ? kInf : static_cast<double>(hits[k - 1].z);
      if (hits[k].nz >= min_nz && (!roofs || z <= highest_floor) && above - z >= body.height_m) {
        floors.push_back(hits[k]);
      }
    }
    return floors;
  };
  bool roofs = config.exclude_roofs;
  if (roofs) {
    roofs = std::any_of(columns.begin(), columns.end(), [&](const std::vector<Surface>& hits) {
      return !floorsOf(hits, true).empty();
    });
  }
  for (std::vector<Surface>& hits : columns) hits = floorsOf(hits, roofs);
  column_offsets_.assign(columns.size() + 1, 0);
  for (std::size_t k = 0; k < columns.size(); ++k) {
    column_offsets_[k + 1] = column_offsets_[k] + static_cast<int>(columns[k].size());
  }
  cells_.resize(static_cast<std::size_t>(column_offsets_.back()));
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const std::size_t k = static_cast<std::size_t>(columnIndex(ix, iy));
      for (std::size_t l = 0; l < columns[k].size(); ++l) {
        Cell& cell = cells_[static_cast<std::size_t>(column_offsets_[k]) + l];
        cell.ix = ix;
        cell.iy = iy;
        cell.z = columns[k][l].z;
        cell.next.fill(-1);
      }
    }
  }
  columns.clear();

  // 2. Walkable: floor under the whole footprint (holes) and the body free standing there.
  const int reach = static_cast<int>(std::ceil(body.radius_m / cell_m_));
  std::vector<std::pair<int, int>> footprint;
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      if ((dx * dx + dy * dy) * cell_m_ * cell_m_ <= body.radius_m * body.radius_m + 1e-12) {
        footprint.emplace_back(dx, dy);
      }
    }
  }
  const auto hasFloorNear = [&](int ix, int iy, double z) {
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return false;
    const std::size_t k = static_cast<std::size_t>(columnIndex(ix, iy));
    for (int c = column_offsets_[k]; c < column_offsets_[k + 1]; ++c) {
      if (std::abs(cells_[static_cast<std::size_t>(c)].z - z) <= step_m_) return true;
    }
    return false;
  };
  sim::BodySpec grown = body;
  grown.radius_m += config.body_margin_m;
  parallelFor(cells_.size(), config.threads, "body clearance", progress, [&](std::size_t c) {
    Cell& cell = cells_[c];
    for (const auto& [dx, dy] : footprint) {
      if (!hasFloorNear(cell.ix + dx, cell.iy + dy, cell.z)) return;
    }
    const Eigen::Vector2d p = columnCentre(cell.ix, cell.iy);
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = Eigen::Vector3d(p.x(), p.y(), cell.z);
    cell.walkable = world.isFree(grown, X_WB);
  });

  // 3. Neighbours within the step height: orthogonal first, then diagonals between them.
  const auto walkableIn = [&](int ix, int iy, double z) {
    return walkableInColumn(ix, iy, z, step_m_);
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (Cell& cell : cells_) {
      if (!cell.walkable) continue;
      for (int d = pass; d < 8; d += 2) {
        if (pass == 1 && (cell.next[static_cast<std::size_t>(d - 1)] < 0 ||
                          cell.next[static_cast<std::size_t>((d + 1) % 8)] < 0)) {
          continue;
        }
        cell.next[static_cast<std::size_t>(d)] =
            walkableIn(cell.ix + kDx[d], cell.iy + kDy[d], cell.z);
      }
    }
  }
  // Links are symmetric only where both ends chose each other; make them so.
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    for (int d = 0; d < 8; ++d) {
      const int o = cells_[c].next[static_cast<std::size_t>(d)];
      if (o >= 0 &&
          cells_[static_cast<std::size_t>(o)].next[static_cast<std::size_t>((d + 4) % 8)] !=
              static_cast<int>(c)) {
        cells_[c].next[static_cast<std::size_t>(d)] = -1;
      }
    }
  }

  // 4. Connected regions; keep the largest (the one with the lowest cell index on ties).
  std::vector<int> sizes;
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    if (!cells_[c].walkable || cells_[c].region >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    int count = 0;
    std::vector<int> stack = {static_cast<int>(c)};
    cells_[c].region = id;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      ++count;
      for (int v : cells_[static_cast<std::size_t>(u)].next) {
        if (v >= 0 && cells_[static_cast<std::size_t>(v)].region < 0) {
          cells_[static_cast<std::size_t>(v)].region = id;
          stack.push_back(v);
        }
      }
    }
    sizes.push_back(count);
  }
  region_count_ = static_cast<int>(sizes.size());
  if (config.largest_region_only && !sizes.empty()) {
    const int keep = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    for (Cell& cell : cells_) {
      if (cell.walkable && cell.region != keep) {
        cell.walkable = false;
        cell.next.fill(-1);
        dropped_area_m2_ += cell_m_ * cell_m_;
      }
    }
    region_count_ = 1;
  }
  walkable_count_ = 0;
  for (const Cell& cell : cells_) walkable_count_ += cell.walkable ? 1 : 0;

  // 5. Clearance: grid distance to the nearest cell at the edge of the walkable floor.
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    Cell& cell = cells_[c];
    cell.clearance_m = kInfF;
    if (!cell.walkable) {
      cell.clearance_m = 0.0f;
      continue;
    }
    const bool edge = std::any_of(cell.next.begin(), cell.next.end(), [](int v) { return v < 0; });
    if (edge) {
      cell.clearance_m = 0.0f;
      queue.emplace(0.0f, static_cast<int>(c));
    }
  }
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > cells_[static_cast<std::size_t>(u)].clearance_m) continue;
    for (int k = 0; k < 8; ++k) {
      const int v = cells_[static_cast<std::size_t>(u)].next[static_cast<std::size_t>(k)];
      if (v < 0) continue;
      const float nd = d + static_cast<float>(cell_m_ * (k % 2 ? std::sqrt(2.0) : 1.0));
      if (nd < cells_[static_cast<std::size_t>(v)].clearance_m) {
        cells_[static_cast<std::size_t>(v)].clearance_m = nd;
        queue.emplace(nd, v);
      }
    }
  }
}

Eigen::Vector2d WalkableGrid::columnCentre(int ix, int iy) const {
  return origin_ + Eigen::Vector2d((ix + 0.5) * cell_m_, (iy + 0.5) * cell_m_);
}

Eigen::Vector3d WalkableGrid::floorPoint(int c) const {
  const Cell& cell = this->cell(c);
  const Eigen::Vector2d p = columnCentre(cell.ix, cell.iy);
  return {p.x(), p.y(), static_cast<double>(cell.z)};
}

int WalkableGrid::walkableInColumn(int ix, int iy, double z, double tolerance_m) const {
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return -1;
  const std::size_t k = static_cast<std::size_t>(columnIndex(ix, iy));
  int best = -1;
  double best_dz = kInf;
  for (int c = column_offsets_[k]; c < column_offsets_[k + 1]; ++c) {
    const Cell& o = cells_[static_cast<std::size_t>(c)];
    const double dz = std::abs(o.z - z);
    if (o.walkable && dz <= tolerance_m && dz < best_dz) {
      best = c;
      best_dz = dz;
    }
  }
  return best;
}

int WalkableGrid::findWalkable(double x, double y, double z, double tolerance_m) const {
  const int ix = static_cast<int>(std::floor((x - origin_.x()) / cell_m_));
  const int iy = static_cast<int>(std::floor((y - origin_.y()) / cell_m_));
  return walkableInColumn(ix, iy, z, tolerance_m);
}

int WalkableGrid::nearestWalkable(const Eigen::Vector3d& p_W, double radius_m,
                                  double tolerance_m) const {
  const int r = static_cast<int>(std::ceil(radius_m / cell_m_));
  const int cx = static_cast<int>(std::floor((p_W.x() - origin_.x()) / cell_m_));
  const int cy = static_cast<int>(std::floor((p_W.y() - origin_.y()) / cell_m_));
  int best = -1;
  double best_d = kInf;
  for (int iy = std::max(0, cy - r); iy <= std::min(ny_ - 1, cy + r); ++iy) {
    for (int ix = std::max(0, cx - r); ix <= std::min(nx_ - 1, cx + r); ++ix) {
      const std::size_t k = static_cast<std::size_t>(columnIndex(ix, iy));
      for (int c = column_offsets_[k]; c < column_offsets_[k + 1]; ++c) {
        const Cell& o = cells_[static_cast<std::size_t>(c)];
        if (!o.walkable || std::abs(o.z - p_W.z()) > tolerance_m) continue;
        const double d = (columnCentre(ix, iy) - p_W.head<2>()).norm();
        if (d <= radius_m && d < best_d) {
          best = c;
          best_d = d;
        }
      }
    }
  }
  return best;
}

bool WalkableGrid::walkStraight(int a, int b, double* min_clearance_m) const {
  double clearance = std::min(cell(a).clearance_m, cell(b).clearance_m);
  const Eigen::Vector3d pa = floorPoint(a);
  const Eigen::Vector3d pb = floorPoint(b);
  const double length = (pb - pa).head<2>().norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / (0.5 * cell_m_))));
  int cur = a;
  bool ok = true;
  for (int k = 1; k <= steps && ok; ++k) {
    const Eigen::Vector3d p = pa + (pb - pa) * (static_cast<double>(k) / steps);
    const int ix = static_cast<int>(std::floor((p.x() - origin_.x()) / cell_m_));
    const int iy = static_cast<int>(std::floor((p.y() - origin_.y()) / cell_m_));
    const Cell& c = cell(cur);
    if (ix == c.ix && iy == c.iy) continue;
    int found = -1;
    for (int d = 0; d < 8; ++d) {
      const int o = c.next[static_cast<std::size_t>(d)];
      if (o >= 0 && cell(o).ix == ix && cell(o).iy == iy) found = o;
    }
    if (found < 0) {
      ok = false;
      break;
    }
    cur = found;
    clearance = std::min(clearance, static_cast<double>(cell(cur).clearance_m));
  }
  ok = ok && cur == b;
  if (min_clearance_m) *min_clearance_m = ok ? clearance : 0.0;
  return ok;
}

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

namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(static_cast<std::size_t>(n)) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  }
  bool unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    return true;
  }
};

}  // namespace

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

// ---------------------------------------------------------------------------------------------
// The whole build

std::vector<ViewpointRecord> graphRecords(const sim::CollisionWorld& world,
                                          const std::vector<Eigen::Vector3d>& cameras,
                                          const std::vector<std::pair<int, int>>& edges,
                                          double camera_height_m, std::uint64_t seed,
                                          unsigned threads, const GraphBuildProgress& progress) {
  const std::size_t n = cameras.size();
  std::vector<ViewpointRecord> records(n);
  worldgen::Rng ids = worldgen::Rng(seed).fork(kIdStream);
  std::unordered_set<std::string> used;
  for (std::size_t i = 0; i < n; ++i) {
    ViewpointRecord& r = records[i];
    do {
      r.image_id = ids.hex32();
    } while (!used.insert(r.image_id).second);
    const Eigen::Vector3d& p = cameras[i];
    r.pose = {1, 0, 0, p.x(), 0, 1, 0, p.y(), 0, 0, 1, p.z(), 0, 0, 0, 1};
    r.included = true;
    r.height = camera_height_m;
    r.visible.assign(n, false);
    r.unobstructed.assign(n, false);
  }
  std::vector<std::vector<char>> sight(n);
  parallelFor(n, threads, "visibility", progress, [&](std::size_t i) {
    sight[i].assign(n, 0);
    for (std::size_t j = i + 1; j < n; ++j) sight[i][j] = world.lineOfSight(cameras[i], cameras[j]);
  });
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      records[i].visible[j] = records[j].visible[i] = sight[i][j] != 0;
    }
  }
  // An edge is seen along (MP3D's unobstructed pairs are visible).
  for (const auto& [a, b] : edges) {
    const auto ia = static_cast<std::size_t>(a);
    const auto ib = static_cast<std::size_t>(b);
    records[ia].unobstructed[ib] = records[ib].unobstructed[ia] = true;
    records[ia].visible[ib] = records[ib].visible[ia] = true;
  }
  return records;
}

BuiltGraphStats graphStats(const std::vector<Eigen::Vector3d>& cameras,
                           const std::vector<std::pair<int, int>>& edges) {
  BuiltGraphStats s;
  s.nodes = static_cast<int>(cameras.size());
  s.edges = static_cast<int>(edges.size());
  if (s.nodes == 0) return s;
  std::vector<double> lengths;
  std::vector<int> degree(cameras.size(), 0);
  UnionFind uf(s.nodes);
  for (const auto& [a, b] : edges) {
    lengths.push_back(
        (cameras[static_cast<std::size_t>(a)] - cameras[static_cast<std::size_t>(b)]).norm());
    ++degree[static_cast<std::size_t>(a)];
    ++degree[static_cast<std::size_t>(b)];
    uf.unite(a, b);
  }
  std::unordered_set<int> roots;
  for (int v = 0; v < s.nodes; ++v) roots.insert(uf.find(v));
  s.components = static_cast<int>(roots.size());
  const auto median = [](auto v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? static_cast<double>(v[m]) : 0.5 * (v[m - 1] + v[m]);
  };
  if (!lengths.empty()) {
    s.mean_edge_m =
        std::accumulate(lengths.begin(), lengths.end(), 0.0) / static_cast<double>(lengths.size());
    s.median_edge_m = median(lengths);
  }
  s.mean_degree = 2.0 * s.edges / s.nodes;
  s.median_degree = median(degree);
  s.min_degree = *std::min_element(degree.begin(), degree.end());
  s.max_degree = *std::max_element(degree.begin(), degree.end());
  return s;
}

BuiltGraph buildGraph(const sim::Scene& scene, const sim::CollisionWorld& world,
                      const sim::BodySpec& body, const GraphBuildConfig& config,
                      const EdgeProbability* source, const GraphBuildProgress& progress) {
  validateGraphBuildConfig(config, "graph build");
  const WalkableGrid grid(scene, world, body, config, progress);
  if (grid.walkableCount() == 0) {
    throw InputError(scene.source, "",
                     fmt::format("no walkable floor for body '{}' (radius {} m, height {} m)",
                                 body.name, body.radius_m, body.height_m));
  }
  BuiltGraph out;
  out.walkable_area_m2 = grid.walkableAreaM2();
  out.dropped_area_m2 = grid.droppedAreaM2();

  // Poisson-disk dart throwing over the walkable cells in a seeded random order.
  // Panoramas stand where the body has node_clearance_m to spare (not in the slot behind a
  // sofa), unless no cell has.
  std::vector<int> order;
  for (const double min_clearance : {config.node_clearance_m, 0.0}) {
    for (std::size_t c = 0; c < grid.cells().size(); ++c) {
      const WalkableGrid::Cell& cell = grid.cells()[c];
      if (cell.walkable && cell.clearance_m >= min_clearance) order.push_back(static_cast<int>(c));
    }
    if (!order.empty()) break;
  }
  worldgen::Rng rng = worldgen::Rng(config.seed).fork(kSampleStream);
  rng.shuffle(order);
  const double r = config.spacing_m;
  std::unordered_map<std::int64_t, std::vector<int>> buckets;
  const auto key = [](std::int64_t bx, std::int64_t by) { return bx * 1000003 + by; };
  std::vector<int> node_cells;
  std::vector<Eigen::Vector3d> floors;
  for (int c : order) {
    const Eigen::Vector3d p = grid.floorPoint(c);
    const auto bx = static_cast<std::int64_t>(std::floor(p.x() / r));
    const auto by = static_cast<std::int64_t>(std::floor(p.y() / r));
    bool ok = true;
    for (std::int64_t dy = -1; dy <= 1 && ok; ++dy) {
      for (std::int64_t dx = -1; dx <= 1 && ok; ++dx) {
        const auto it = buckets.find(key(bx + dx, by + dy));
        if (it == buckets.end()) continue;
        for (int k : it->second) {
          const Eigen::Vector3d& q = floors[static_cast<std::size_t>(k)];
          if ((q - p).head<2>().norm() < r && std::abs(q.z() - p.z()) < kStoreySeparationM) {
            ok = false;
            break;
          }
        }
      }
    }
    if (!ok) continue;
    buckets[key(bx, by)].push_back(static_cast<int>(floors.size()));
    floors.push_back(p);
    node_cells.push_back(c);
  }
  out.sampled_nodes = static_cast<int>(floors.size());
  std::vector<Eigen::Vector3d> cameras;
  for (const Eigen::Vector3d& f : floors)
    cameras.push_back(f + Eigen::Vector3d(0, 0, body.camera_height_m));

  const SightClearanceProbability fallback(config.clearance_ref_m);
  const EdgeProbability& p_source = source ? *source : fallback;
  std::vector<PairScore> pairs =
      scorePairs(grid, world, cameras, node_cells, p_source, config, progress);
  const auto pairIndex = [&](int a, int b) {
    const auto it = std::lower_bound(pairs.begin(), pairs.end(), std::make_pair(a, b),
                                     [](const PairScore& p, const std::pair<int, int>& ab) {
                                       return std::make_pair(p.i, p.j) < ab;
                                     });
    NAVBRIDGE_CHECK(it != pairs.end() && it->i == a && it->j == b, "buildGraph: unknown pair");
    return static_cast<std::size_t>(it - pairs.begin());
  };

  // Select, keep the largest component, and check every edge with the planner the embodied
  // bridge and `navbridge validate` use (the straight walk along the surface, else a plan seeded
  // as validate seeds it, in both directions). A pair that fails is excluded (g = +inf) and the
  // selection redone, until every edge passes.
  const Planner planner(world, body, PlannerConfig{});
  std::vector<signed char> straight_ok(pairs.size(), -1);  // cache of the straight walk
  EdgeSelection sel;
  for (int round = 0;; ++round) {
    sel = selectEdges(static_cast<int>(cameras.size()), pairs, config.lambda_d, config.lambda_p,
                      config);
    std::vector<int> remap(cameras.size(), -1);
    out.cameras.clear();
    out.edges.clear();
    for (std::size_t k = 0; k < cameras.size(); ++k) {
      if (sel.component[k] == 0) {
        remap[k] = static_cast<int>(out.cameras.size());
        out.cameras.push_back(cameras[k]);
      }
    }
    std::vector<std::pair<int, int>> original;
    for (const auto& [a, b] : sel.edges) {
      const int ra = remap[static_cast<std::size_t>(a)];
      const int rb = remap[static_cast<std::size_t>(b)];
      if (ra >= 0 && rb >= 0) {
        out.edges.emplace_back(ra, rb);
        original.emplace_back(a, b);
      }
    }
    if (!config.verify_edges) break;
    std::vector<char> bad(out.edges.size(), 0);
    parallelFor(out.edges.size(), config.threads, "edge plans", progress, [&](std::size_t e) {
      const std::size_t k = pairIndex(original[e].first, original[e].second);
      if (pairs[k].straight_clearance_m >= kTrustedClearanceM) return;
      const Eigen::Vector3d fa = floors[static_cast<std::size_t>(original[e].first)];
      const Eigen::Vector3d fb = floors[static_cast<std::size_t>(original[e].second)];
      if (straight_ok[k] < 0) {
        straight_ok[k] = planner.walkStraight(fa, fb, planner.surfaceTop(fa.z(), fb.z())).ok;
      }
      if (straight_ok[k]) return;
      const auto from = static_cast<std::uint64_t>(out.edges[e].first);
      const auto to = static_cast<std::uint64_t>(out.edges[e].second);
      const bool ok = planner.plan(fa, fb, (from << 32) ^ to).status == PlanStatus::kPlanned &&
                      planner.plan(fb, fa, (to << 32) ^ from).status == PlanStatus::kPlanned;
      bad[e] = ok ? 0 : 1;
    });
    int dropped = 0;
    for (std::size_t e = 0; e < bad.size(); ++e) {
      if (!bad[e]) continue;
      pairs[pairIndex(original[e].first, original[e].second)].g_m = kInf;
      ++dropped;
    }
    out.unexecutable_dropped += dropped;
    if (dropped == 0 || round >= 10) break;
  }
  out.selection = std::move(sel);
  out.records = graphRecords(world, out.cameras, out.edges, body.camera_height_m, config.seed,
                             config.threads, progress);
  out.stats = graphStats(out.cameras, out.edges);
  return out;
}

}  // namespace navbridge::bridge
