#pragma once

// EmbodiedSession: the bridge step by step. Where EpisodeRunner::run drives a whole episode with
// an agent::Agent, a session hands each decision to its caller: reset() starts an episode and
// returns the first observation, step(action) executes one action (teleport, kinematic or
// physics, exactly as run() does) and returns the next observation, until the episode ends
// (STOP, max_actions, a fall or an error); record() is then the same EpisodeRecord run() gives.
//
// It is EpisodeRunner::run itself, on a worker thread of the session, with an agent whose act()
// waits for the caller's next step(); so the two can never disagree. Only one of the two threads
// runs at any time.
//
// Thread safety: a session is used by one thread at a time. The world must outlive it.

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "agent/agent.h"
#include "bridge/embodied.h"
#include "bridge/episodes.h"

namespace navbridge::bridge {

class EmbodiedSession {
 public:
  EmbodiedSession(const EmbodiedWorld& world, BridgeConfig config);
  ~EmbodiedSession();  ///< ends a running episode (as a STOP) and the worker thread.
  EmbodiedSession(const EmbodiedSession&) = delete;
  EmbodiedSession& operator=(const EmbodiedSession&) = delete;

  /// Starts `episode` (its path is the reference: front = start, back = goal; a one-node path
  /// is fine when there is no reference). A running episode is ended first, as a STOP. `seed`
  /// seeds every draw, as in EpisodeRunner::run.
  void reset(const Episode& episode, std::uint64_t seed, const std::string& agent_name = "session");
  /// Executes `action` (a candidate of observation(), or STOP). Returns false when the episode
  /// has ended (then record() is final). An action after the end is ignored.
  bool step(const agent::Action& action);

  /// Whether the episode has ended.
  bool done() const { return phase_ == Phase::kDone; }
  /// What the agent sees now (the last observation before the end).
  const agent::Observation& observation() const { return obs_; }
  /// The body's true pose now.
  const PoseSample& pose() const { return pose_; }
  /// The last executed action, or null before the first.
  const ActionRecord* lastAction() const { return has_last_ ? &last_ : nullptr; }
  /// The episode record; complete once done().
  const EpisodeRecord& record() const { return record_; }
  const BridgeConfig& config() const { return runner_.config(); }
  const EmbodiedWorld& world() const { return world_; }

 private:
  enum class Phase { kIdle, kWaitingAction, kRunning, kDone };
  class RelayAgent;
  void work();
  void finishEpisode();

  const EmbodiedWorld& world_;
  EpisodeRunner runner_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  Phase phase_ = Phase::kIdle;
  bool quit_ = false;
  // The episode the worker should run next (set by reset).
  std::optional<Episode> pending_;
  std::uint64_t seed_ = 0;
  std::string agent_name_;
  agent::Action action_;
  agent::Observation obs_;
  PoseSample pose_;
  ActionRecord last_;
  bool has_last_ = false;
  EpisodeRecord record_;
};

}  // namespace navbridge::bridge
