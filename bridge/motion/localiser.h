#pragma once

// Localisation of a body's true pose onto the navigation graph.
//
// After every motion the bridge asks which node the body now stands at: the nearest included
// node (by 3-D distance between floor points) within `radius_m` that the body's camera can see
// (line of sight from the camera to the node's camera centre). When none qualifies the body is
// off-graph: it is localised to the nearest node it can see regardless of distance, or, if it
// sees none, to the nearest node — and the result says so.

#include <Eigen/Core>

#include "bridge/graph/nav_graph.h"
#include "sim/collision.h"

namespace navbridge::bridge {

struct Localisation {
  int node = -1;            ///< the node index localised to (never -1 for a non-empty graph).
  bool off_graph = false;   ///< no visible node within the radius.
  bool visible = true;      ///< the node is in line of sight of the camera.
  double distance_m = 0.0;  ///< floor-point distance to it.
};

class Localiser {
 public:
  /// `collision` may be null (no scene: every node counts as visible).
  Localiser(const NavGraph& graph, const sim::CollisionWorld* collision, double radius_m = 1.0);

  /// Localises a body whose floor point is p_W_floor and whose camera is at p_W_camera.
  Localisation localise(const Eigen::Vector3d& p_W_floor, const Eigen::Vector3d& p_W_camera) const;

 private:
  bool sees(const Eigen::Vector3d& p_W_camera, int node) const;

  const NavGraph& graph_;
  const sim::CollisionWorld* collision_;
  double radius_m_;
};

}  // namespace navbridge::bridge
