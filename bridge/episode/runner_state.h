#pragma once

// EpisodeRunner::State: everything an episode mutates (internal to bridge/episode/runner*.cpp).

#include <Eigen/Core>

#include <limits>
#include <random>
#include <vector>

#include "bridge/episode/runner.h"

namespace navbridge::bridge {

struct EpisodeRunner::State {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // body floor point (true)
  double heading_rad = 0.0;
  double t_s = 0.0;
  double next_record_s = 0.0;
  int node = -1;        // localised node
  bool on_node = true;  // the true pose is exactly the node's (snapped) floor point
  int contacts = 0;
  std::vector<ContactRecord> contact_points;
  bool fell = false;
  // The last plan that failed, and from where: retrying from the same pose gives the same
  // answer, so it is not planned again.
  int failed_target = -1;
  Eigen::Vector3d failed_from = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  PlanResult failed_plan;
  std::vector<PoseSample> trajectory;
  // Noise (bridge/motion/noise.h): the pose the bridge believes, the episode's draws.
  Eigen::Vector3d p_W_believed = Eigen::Vector3d::Zero();
  double heading_believed_rad = 0.0;
  std::mt19937_64 rng;
  double drift_sign = 1.0;
};

}  // namespace navbridge::bridge
