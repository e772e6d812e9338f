// WalkableGrid: the walkable floor of a scene for a body (step 1 of docs/build-graph.md's method).

#include "bridge/authoring/graph_build.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include "bridge/authoring/graph_build_internal.h"

namespace navbridge::bridge {
namespace {

using graph_build_internal::kInf;
using graph_build_internal::kInfF;
using graph_build_internal::parallelFor;

// Direction k of the 8-neighbourhood, counter-clockwise from +x: even k orthogonal, odd diagonal.
constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

struct Surface {
  float z;
  float nz;
};

}  // namespace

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
    std::vector<DroppedRegion> regions(sizes.size());
    const double inf = std::numeric_limits<double>::infinity();
    for (DroppedRegion& r : regions) {
      r.min_W = Eigen::Vector2d::Constant(inf);
      r.max_W = Eigen::Vector2d::Constant(-inf);
    }
    for (std::size_t c = 0; c < cells_.size(); ++c) {
      Cell& cell = cells_[c];
      if (cell.walkable && cell.region != keep) {
        DroppedRegion& r = regions[static_cast<std::size_t>(cell.region)];
        const Eigen::Vector3d p = floorPoint(static_cast<int>(c));
        r.area_m2 += cell_m_ * cell_m_;
        r.centroid_W += p;
        r.min_W = r.min_W.cwiseMin(p.head<2>());
        r.max_W = r.max_W.cwiseMax(p.head<2>());
        r.cells_W.push_back(p);
        r.cell_m = cell_m_;
        cell.walkable = false;
        cell.next.fill(-1);
        dropped_area_m2_ += cell_m_ * cell_m_;
      }
    }
    for (std::size_t id = 0; id < regions.size(); ++id) {
      if (static_cast<int>(id) == keep) continue;
      DroppedRegion r = regions[id];
      r.centroid_W /= static_cast<double>(sizes[id]);
      dropped_regions_.push_back(r);
    }
    std::stable_sort(
        dropped_regions_.begin(), dropped_regions_.end(),
        [](const DroppedRegion& x, const DroppedRegion& y) { return x.area_m2 > y.area_m2; });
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

}  // namespace navbridge::bridge
