#include "bridge/authoring/worldgen/graph_builder.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <numeric>
#include <tuple>

#include "bridge/authoring/worldgen/obstacles.h"

namespace navbridge::bridge::worldgen {
namespace {

constexpr double kLatticeM = 0.1;
constexpr double kRoomNodeMarginM = 0.15;  // room nodes keep body radius + this from obstacles
constexpr double kDoorNodeMarginM = 0.05;
constexpr double kStairFootM = 0.45;  // foot node before the first riser
constexpr double kStairHeadM = 0.4;   // head node after the last riser

double roundMm(double v) { return std::round(v * 1000.0) / 1000.0; }

struct Edge {
  int a, b;
  double length;
  bool stairs;
};

struct Candidate {
  std::vector<GraphNode> nodes;
  std::vector<Edge> edges;  // all candidate edges
};

class Builder {
 public:
  Builder(const House& house, Rng& rng, const GraphConfig& config)
      : house_(house), rng_(rng), config_(config), map_(house) {}

  std::optional<HouseGraph> build() {
    fixedNodes();
    for (const GraphNode& n : fixed_) {
      if (map_.clearance(n.position.head<2>(), n.floor) <
          config_.body_radius_m + kDoorNodeMarginM - 1e-9) {
        if (n.kind != NodeKind::kStairs) return std::nullopt;
      }
    }
    latticeCandidates();
    for (double spacing : config_.spacings_m) {
      Candidate cand;
      cand.nodes = fixed_;
      fillRooms(spacing, cand.nodes);
      candidateEdges(cand);
      for (double k : config_.prune_factors) {
        if (auto g = finish(cand, k)) return g;
      }
    }
    return std::nullopt;
  }

 private:
  GraphNode makeNode(const Eigen::Vector2d& xy, double floor_z, int floor, int room,
                     NodeKind kind) const {
    GraphNode n;
    n.position = Eigen::Vector3d(roundMm(xy.x()), roundMm(xy.y()),
                                 roundMm(floor_z + config_.camera_height_m));
    n.floor = floor;
    n.room = room;
    n.kind = kind;
    return n;
  }

  void fixedNodes() {
    for (const Door& d : house_.doors) {
      const double dist = static_cast<double>(rng_.uniformInt(65, 85)) / 100.0;
      Eigen::Vector2d normal = Eigen::Vector2d::Zero();
      normal[d.normal_axis] = 1.0;
      const double z = house_.levels[static_cast<std::size_t>(d.floor)].floor_z;
      for (const int room : {d.room_a, d.room_b}) {
        const Eigen::Vector2d c = house_.rooms[static_cast<std::size_t>(room)].box.center();
        const double side = (c - d.center).dot(normal) > 0 ? 1.0 : -1.0;
        fixed_.push_back(
            makeNode(d.center + side * dist * normal, z, d.floor, room, NodeKind::kDoorway));
      }
    }
    if (house_.stairs) {
      const Staircase& st = *house_.stairs;
      const double s0 = -kStairFootM;
      const double s1 = st.lengthM() + kStairHeadM;
      const double z0 = house_.levels[0].floor_z;
      stair_first_ = static_cast<int>(fixed_.size());
      fixed_.push_back(makeNode(st.pointAt(s0), z0, 0, st.room_lower, NodeKind::kStairs));
      for (int i = 1; i <= 2; ++i) {
        const double s = s0 + (s1 - s0) * i / 3.0;
        fixed_.push_back(
            makeNode(st.pointAt(s), z0 + st.treadHeight(s), 0, st.room_lower, NodeKind::kStairs));
      }
      fixed_.push_back(
          makeNode(st.pointAt(s1), house_.levels[1].floor_z, 1, st.room_upper, NodeKind::kStairs));
    }
  }

  bool onFlight(int ix) const {
    return stair_first_ >= 0 && (ix == stair_first_ + 1 || ix == stair_first_ + 2);
  }

  // Free lattice points of every room, in a random order.
  void latticeCandidates() {
    lattice_.resize(house_.rooms.size());
    for (std::size_t r = 0; r < house_.rooms.size(); ++r) {
      const PlanRoom& room = house_.rooms[r];
      const double need = config_.body_radius_m + kRoomNodeMarginM;
      const Eigen::Vector2d lo = room.interior.min() + Eigen::Vector2d::Constant(need);
      const Eigen::Vector2d hi = room.interior.max() - Eigen::Vector2d::Constant(need);
      for (double x = lo.x(); x <= hi.x() + 1e-9; x += kLatticeM) {
        for (double y = lo.y(); y <= hi.y() + 1e-9; y += kLatticeM) {
          const Eigen::Vector2d p(roundMm(x), roundMm(y));
          if (map_.clearance(p, room.floor) >= need) lattice_[r].push_back(p);
        }
      }
      rng_.shuffle(lattice_[r]);
    }
  }

  void fillRooms(double spacing, std::vector<GraphNode>& nodes) const {
    for (std::size_t r = 0; r < house_.rooms.size(); ++r) {
      const PlanRoom& room = house_.rooms[r];
      const double z = house_.levels[static_cast<std::size_t>(room.floor)].floor_z;
      for (const Eigen::Vector2d& p : lattice_[r]) {
        bool far = true;
        for (const GraphNode& n : nodes) {
          if (n.floor == room.floor && (n.position.head<2>() - p).norm() < spacing) {
            far = false;
            break;
          }
        }
        if (far) nodes.push_back(makeNode(p, z, room.floor, static_cast<int>(r), NodeKind::kRoom));
      }
    }
  }

  void candidateEdges(Candidate& cand) const {
    const auto& nodes = cand.nodes;
    const int n = static_cast<int>(nodes.size());
    for (int i = 0; i < n; ++i) {
      if (onFlight(i)) continue;
      for (int j = i + 1; j < n; ++j) {
        if (onFlight(j) ||
            nodes[static_cast<std::size_t>(i)].floor != nodes[static_cast<std::size_t>(j)].floor) {
          continue;
        }
        const Eigen::Vector2d a = nodes[static_cast<std::size_t>(i)].position.head<2>();
        const Eigen::Vector2d b = nodes[static_cast<std::size_t>(j)].position.head<2>();
        const double len = (a - b).norm();
        if (len > config_.max_edge_m || len < 0.3) continue;
        if (map_.segmentClearance(a, b, nodes[static_cast<std::size_t>(i)].floor) <
            config_.body_radius_m + 1e-6) {
          continue;
        }
        cand.edges.push_back({i, j, len, false});
      }
    }
    if (stair_first_ >= 0) {
      for (int k = 0; k < 3; ++k) {
        const int i = stair_first_ + k;
        const int j = i + 1;
        const Eigen::Vector3d& a = nodes[static_cast<std::size_t>(i)].position;
        const Eigen::Vector3d& b = nodes[static_cast<std::size_t>(j)].position;
        if (map_.stairSegmentClearance(a.head<2>(), b.head<2>()) >= config_.body_radius_m + 1e-6) {
          cand.edges.push_back({i, j, (a - b).norm(), true});
        }
      }
    }
  }

  std::optional<HouseGraph> finish(const Candidate& cand, double prune) const {
    const int n = static_cast<int>(cand.nodes.size());
    std::vector<std::vector<int>> adj(static_cast<std::size_t>(n));
    for (const Edge& e : cand.edges) {
      adj[static_cast<std::size_t>(e.a)].push_back(e.b);
      adj[static_cast<std::size_t>(e.b)].push_back(e.a);
    }
    for (auto& list : adj) std::sort(list.begin(), list.end());
    auto pos = [&](int i) { return cand.nodes[static_cast<std::size_t>(i)].position; };
    std::vector<char> keep(cand.edges.size(), 1);
    for (std::size_t k = 0; k < cand.edges.size(); ++k) {
      const Edge& e = cand.edges[k];
      if (e.stairs) continue;
      const auto& na = adj[static_cast<std::size_t>(e.a)];
      const auto& nb = adj[static_cast<std::size_t>(e.b)];
      std::vector<int> common;
      std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
      for (int c : common) {
        if (onFlight(c)) continue;
        const double ac = (pos(e.a) - pos(c)).squaredNorm();
        const double cb = (pos(c) - pos(e.b)).squaredNorm();
        if (ac + cb < prune * e.length * e.length) {
          keep[k] = 0;
          break;
        }
      }
    }
    // The minimum spanning forest of the candidates stays, so pruning never disconnects.
    std::vector<std::size_t> order(cand.edges.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      const Edge& a = cand.edges[x];
      const Edge& b = cand.edges[y];
      return std::tie(a.length, a.a, a.b) < std::tie(b.length, b.a, b.b);
    });
    std::vector<int> parent(static_cast<std::size_t>(n));
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int x) {
      while (parent[static_cast<std::size_t>(x)] != x) {
        x = parent[static_cast<std::size_t>(x)] =
            parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      }
      return x;
    };
    for (std::size_t k : order) {
      const int ra = root(cand.edges[k].a);
      const int rb = root(cand.edges[k].b);
      if (ra != rb) {
        parent[static_cast<std::size_t>(ra)] = rb;
        keep[k] = 1;
      }
    }
    // The largest component (the lowest root index among equals).
    std::vector<int> size(static_cast<std::size_t>(n), 0);
    for (int i = 0; i < n; ++i) ++size[static_cast<std::size_t>(root(i))];
    int best = 0;
    for (int i = 0; i < n; ++i) {
      if (size[static_cast<std::size_t>(i)] > size[static_cast<std::size_t>(best)]) best = i;
    }
    std::vector<char> room_seen(house_.rooms.size(), 0);
    for (int i = 0; i < n; ++i) {
      if (root(i) == best)
        room_seen[static_cast<std::size_t>(cand.nodes[static_cast<std::size_t>(i)].room)] = 1;
    }
    if (std::find(room_seen.begin(), room_seen.end(), 0) != room_seen.end()) return std::nullopt;
    if (stair_first_ >= 0 && root(stair_first_) != best) return std::nullopt;

    // Record order: storey, room, kind, creation.
    std::vector<int> members;
    for (int i = 0; i < n; ++i) {
      if (root(i) == best) members.push_back(i);
    }
    std::stable_sort(members.begin(), members.end(), [&](int x, int y) {
      const GraphNode& a = cand.nodes[static_cast<std::size_t>(x)];
      const GraphNode& b = cand.nodes[static_cast<std::size_t>(y)];
      return std::make_tuple(a.floor, a.room, static_cast<int>(a.kind)) <
             std::make_tuple(b.floor, b.room, static_cast<int>(b.kind));
    });
    std::vector<int> new_ix(static_cast<std::size_t>(n), -1);
    for (std::size_t k = 0; k < members.size(); ++k) {
      new_ix[static_cast<std::size_t>(members[k])] = static_cast<int>(k);
    }
    HouseGraph g;
    for (int m : members) g.nodes.push_back(cand.nodes[static_cast<std::size_t>(m)]);
    double total = 0.0;
    for (std::size_t k = 0; k < cand.edges.size(); ++k) {
      if (!keep[k]) continue;
      const Edge& e = cand.edges[k];
      const int a = new_ix[static_cast<std::size_t>(e.a)];
      const int b = new_ix[static_cast<std::size_t>(e.b)];
      if (a < 0 || b < 0) continue;
      g.edges.emplace_back(std::min(a, b), std::max(a, b));
      total += e.length;
    }
    std::sort(g.edges.begin(), g.edges.end());
    const double nn = static_cast<double>(g.nodes.size());
    g.mean_edge_m = g.edges.empty() ? 0.0 : total / static_cast<double>(g.edges.size());
    g.mean_degree = 2.0 * static_cast<double>(g.edges.size()) / nn;
    if (g.mean_edge_m < config_.mean_edge_min_m || g.mean_edge_m > config_.mean_edge_max_m ||
        g.mean_degree < config_.mean_degree_min || g.mean_degree > config_.mean_degree_max) {
      return std::nullopt;
    }
    std::vector<char> on_stairs(g.nodes.size(), 0);
    if (stair_first_ >= 0) {
      for (int k = 0; k < 4; ++k) {
        on_stairs[static_cast<std::size_t>(new_ix[static_cast<std::size_t>(stair_first_ + k)])] = 1;
      }
    }
    records(g, on_stairs);
    return g;
  }

  void records(HouseGraph& g, const std::vector<char>& on_stairs) const {
    const std::size_t n = g.nodes.size();
    Rng ids = rng_.fork(0x1d5);
    g.records.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      ViewpointRecord& r = g.records[i];
      r.image_id = ids.hex32();
      const Eigen::Vector3d& p = g.nodes[i].position;
      r.pose = {1, 0, 0, p.x(), 0, 1, 0, p.y(), 0, 0, 1, p.z(), 0, 0, 0, 1};
      r.included = true;
      r.height = config_.camera_height_m;
      r.visible.assign(n, false);
      r.unobstructed.assign(n, false);
    }
    for (const auto& [a, b] : g.edges) {
      g.records[static_cast<std::size_t>(a)].unobstructed[static_cast<std::size_t>(b)] = true;
      g.records[static_cast<std::size_t>(b)].unobstructed[static_cast<std::size_t>(a)] = true;
    }
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const GraphNode& a = g.nodes[i];
        const GraphNode& b = g.nodes[j];
        // Nodes at one camera height of one storey see each other when nothing tall is in
        // between; the staircase's nodes see each other.
        bool see = g.records[i].unobstructed[j] || (on_stairs[i] && on_stairs[j]);
        if (!see && a.floor == b.floor && a.position.z() == b.position.z()) {
          see = map_.lineOfSight(a.position.head<2>(), b.position.head<2>(), a.floor,
                                 config_.camera_height_m);
        }
        g.records[i].visible[j] = g.records[j].visible[i] = see;
      }
    }
  }

  const House& house_;
  Rng& rng_;
  GraphConfig config_;
  ObstacleMap map_;
  std::vector<GraphNode> fixed_;
  int stair_first_ = -1;
  std::vector<std::vector<Eigen::Vector2d>> lattice_;
};

}  // namespace

std::optional<HouseGraph> buildHouseGraph(const House& house, Rng& rng, const GraphConfig& config) {
  return Builder(house, rng, config).build();
}

}  // namespace navbridge::bridge::worldgen
