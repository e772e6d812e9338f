#include "bridge/authoring/graph_build.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "bridge/authoring/graph_build_internal.h"
#include "bridge/motion/planner.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/rng.h"

namespace navbridge::bridge {
namespace {

using graph_build_internal::kInf;
using graph_build_internal::parallelFor;
using graph_build_internal::UnionFind;

// Nodes further apart in height than this do not exclude each other in the Poisson sampling.
constexpr double kStoreySeparationM = 1.0;
// Ranges of the settings (docs/build-graph.md).
constexpr double kMinGraphCellM = 0.02;
constexpr double kMinGraphSpacingM = 0.5;
constexpr double kMaxGraphSpacingM = 50.0;
constexpr unsigned kMaxGraphThreads = 256;
constexpr double kMaxGraphGridCells = 25e6;  // about 1.2 GB of columns before any ray is cast

// Stream tags of the seed.
constexpr std::uint64_t kSampleStream = 1;
constexpr std::uint64_t kIdStream = 2;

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
  if (!(std::isfinite(c.node_clearance_m) && c.node_clearance_m >= 0.0 &&
        c.node_clearance_m <= 10.0)) {
    throw InputError(source, "--node-clearance",
                     fmt::format("expected a number in [0, 10] m, got {}", c.node_clearance_m));
  }
  if (!(std::isfinite(c.arrival_tolerance_m) && c.arrival_tolerance_m >= 0.0 &&
        c.arrival_tolerance_m <= 1.0)) {
    throw InputError(source, "--arrival-tolerance",
                     fmt::format("expected a number in [0, 1] m, got {}", c.arrival_tolerance_m));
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
  // Lower bounds: finer grids and denser panoramas cost without bound (the grid grows with
  // 1/cell^2, visibility with the square of the node count) and buy nothing for VLN graphs.
  if (c.cell_m < kMinGraphCellM) {
    throw InputError(source, "--cell",
                     fmt::format("expected at least {} m, got {}", kMinGraphCellM, c.cell_m));
  }
  if (c.spacing_m < kMinGraphSpacingM || c.spacing_m > kMaxGraphSpacingM) {
    throw InputError(source, "--spacing",
                     fmt::format("expected metres in [{}, {}], got {}", kMinGraphSpacingM,
                                 kMaxGraphSpacingM, c.spacing_m));
  }
  if (c.threads > kMaxGraphThreads) {
    throw InputError(
        source, "--threads",
        fmt::format("expected 0 (all cores) to {}, got {}", kMaxGraphThreads, c.threads));
  }
}

namespace {

// Refuses scenes whose walkable grid would exhaust memory (the same check is in graph_fit.cpp).
void checkGraphGridSize(const sim::Scene& scene, double cell_m) {
  const Eigen::AlignedBox3d& b = scene.bounds;
  if (b.isEmpty()) return;
  const double nx = std::ceil((b.max().x() - b.min().x()) / cell_m);
  const double ny = std::ceil((b.max().y() - b.min().y()) / cell_m);
  if (!(nx * ny <= kMaxGraphGridCells)) {
    throw InputError(scene.source, "",
                     fmt::format("the walkable grid would have {:.0f} x {:.0f} cells ({:.1f} x "
                                 "{:.1f} m at --cell {} m), more than the limit of {:.0f}; use a "
                                 "coarser --cell or a smaller scene",
                                 nx, ny, b.max().x() - b.min().x(), b.max().y() - b.min().y(),
                                 cell_m, kMaxGraphGridCells));
  }
}

// Whether the planner stands `body` on the floor point p (floor found within the step height of
// p, the body free there, as a plan's start and goal need without snapping) and finds floor
// under it at every pose within `arrival_m` of p (16 directions at that distance): a driven body
// arrives anywhere there and plans on from where it stands.
bool standsAndArrives(const Planner& planner, const sim::CollisionWorld& world,
                      const sim::BodySpec& body, const Eigen::Vector3d& p, double arrival_m) {
  const double top = planner.surfaceTop(p.z(), p.z());
  const auto floorNear = [&](double x, double y) {
    const auto s = planner.surfacePoint(x, y, top);
    return s && std::abs(s->z() - p.z()) <= body.max_step_height_m ? s : std::nullopt;
  };
  const auto at = floorNear(p.x(), p.y());
  if (!at) return false;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = *at;
  if (!world.isFree(body, X_WB)) return false;
  if (arrival_m <= 0.0) return true;
  constexpr int kDirections = 16;
  for (int k = 0; k < kDirections; ++k) {
    const double a = kTwoPi * k / kDirections;
    if (!floorNear(p.x() + arrival_m * std::cos(a), p.y() + arrival_m * std::sin(a))) return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The whole build

std::vector<ViewpointRecord> graphRecords(const sim::CollisionWorld& world,
                                          const std::vector<Eigen::Vector3d>& cameras,
                                          const std::vector<std::pair<int, int>>& edges,
                                          double camera_height_m, std::uint64_t seed,
                                          unsigned threads, const GraphBuildProgress& progress) {
  const std::size_t n = cameras.size();
  std::vector<ViewpointRecord> records(n);
  Rng ids = Rng(seed).fork(kIdStream);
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
  checkGraphGridSize(scene, config.cell_m);
  const WalkableGrid grid(scene, world, body, config, progress);
  if (grid.walkableCount() == 0) {
    throw InputError(scene.source, "",
                     fmt::format("no walkable floor for body '{}' (radius {} m, height {} m)",
                                 body.name, body.radius_m, body.height_m));
  }
  BuiltGraph out;
  out.walkable_area_m2 = grid.walkableAreaM2();
  out.dropped_area_m2 = grid.droppedAreaM2();
  out.dropped_regions = grid.droppedRegions();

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
  Rng rng = Rng(config.seed).fork(kSampleStream);
  rng.shuffle(order);
  // The planner the embodied bridge and `navbridge validate` use: it stands the body on a node
  // and plans from where the body arrives near it.
  const Planner planner(world, body, PlannerConfig{});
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
    if (!standsAndArrives(planner, world, body, p, config.arrival_tolerance_m)) {
      ++out.unsupported_rejected;
      continue;
    }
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

  // Select, keep the largest component, and check every edge with the planner (the straight
  // walk along the surface, else a plan seeded as validate seeds it, in both directions). A pair
  // that fails is excluded (g = +inf) and the selection redone, until every edge passes.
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
