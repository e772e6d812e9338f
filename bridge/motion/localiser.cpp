#include "bridge/motion/localiser.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace navbridge::bridge {

Localiser::Localiser(const NavGraph& graph, const sim::CollisionWorld* collision, double radius_m)
    : graph_(graph), collision_(collision), radius_m_(radius_m) {}

bool Localiser::sees(const Eigen::Vector3d& p_W_camera, int node) const {
  return collision_ == nullptr || collision_->lineOfSight(p_W_camera, graph_.position(node));
}

Localisation Localiser::localise(const Eigen::Vector3d& p_W_floor,
                                 const Eigen::Vector3d& p_W_camera) const {
  // Nodes by distance; ties keep index order, so the result is deterministic.
  std::vector<std::pair<double, int>> order;
  order.reserve(static_cast<std::size_t>(graph_.size()));
  for (int i = 0; i < graph_.size(); ++i) {
    if (graph_.included(i)) order.emplace_back((graph_.floorPoint(i) - p_W_floor).norm(), i);
  }
  std::sort(order.begin(), order.end());
  Localisation out;
  if (order.empty()) return out;
  for (const auto& [d, i] : order) {
    if (d > radius_m_) break;
    if (sees(p_W_camera, i)) {
      out.node = i;
      out.distance_m = d;
      return out;
    }
  }
  out.off_graph = true;
  for (const auto& [d, i] : order) {
    if (sees(p_W_camera, i)) {
      out.node = i;
      out.distance_m = d;
      return out;
    }
  }
  out.node = order.front().second;
  out.distance_m = order.front().first;
  out.visible = false;
  return out;
}

}  // namespace navbridge::bridge
