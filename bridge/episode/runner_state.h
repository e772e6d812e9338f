#pragma once

// EpisodeRunner::State: everything an episode mutates (internal to bridge/episode/runner*.cpp).

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "bridge/episode/runner.h"
#include "sim/core/rng.h"

namespace navbridge::bridge {

// The seed of a plan from `from_W` toward node `target`: from the pose's bits and the target,
// never from the episode, so that the same pose gives the same plan in every episode (the
// instructions of one path get one verdict; docs/planning.md).
inline std::uint64_t poseSeed(const Eigen::Vector3d& from_W, int target) {
  std::uint64_t seed = mixSeed(static_cast<std::uint64_t>(target) + 0x706F7365ull);
  for (int i = 0; i < 3; ++i) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &from_W[i], sizeof bits);
    seed = combineSeed(seed, bits);
  }
  return seed;
}

struct EpisodeRunner::State {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // body floor point (true)
  double heading_rad = 0.0;
  double t_s = 0.0;
  double next_record_s = 0.0;
  int node = -1;        // localised node
  bool on_node = true;  // the true pose is exactly the node's (snapped) floor point
  int contacts = 0;
  std::vector<ContactRecord> contact_points;
  bool fell = false;                     // the episode ends: a fall or a numerical failure
  bool fell_outcome = false;             // an action ended with outcome fell
  std::vector<PoseSample> action_poses;  // the true pose at the start and after every action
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

  // What a physics drive left: the contact events from `events0` on, and the drive's outcome,
  // reason and blocking object in `rec`; a fall or a numerical failure ends the episode. The
  // body is off its node afterwards.
  void takeDrive(const std::vector<sim::ContactEvent>& events, std::size_t events0,
                 const DriveResult& drive, ActionRecord& rec) {
    contacts += static_cast<int>(events.size() - events0);
    for (std::size_t i = events0; i < events.size(); ++i)
      contact_points.push_back({events[i].time_s, events[i].p_W, events[i].object_id});
    rec.outcome = drive.outcome;
    rec.reason = drive.reason;
    if (drive.blocking_object >= 0) rec.blocking_object = drive.blocking_object;
    if (drive.outcome == ActionOutcome::kFell || drive.outcome == ActionOutcome::kNumericalFailure)
      fell = true;
    if (drive.outcome == ActionOutcome::kFell) fell_outcome = true;
    on_node = false;
  }
};

}  // namespace navbridge::bridge
