#pragma once

// EmbodiedSession: the bridge step by step for callers that are not an agent::Agent (the Python
// modules). reset() starts an episode and gives the first observation, step(action) executes one
// action (teleport, kinematic or physics) through EpisodeRunner::step, exactly as run() does,
// until the episode ends (STOP, max_actions, a fall or an error); record() is then the same
// EpisodeRecord run() gives. What the session adds to the runner: an exception inside the
// runner ends the episode as "error" with its message (as evaluation records it), never the
// caller's loop.
//
// Thread safety: a session is used by one thread at a time. The world must outlive it.

#include <cstdint>
#include <optional>
#include <string>

#include "agent/agent.h"
#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"

namespace navbridge::bridge {

class EmbodiedSession {
 public:
  EmbodiedSession(const EmbodiedWorld& world, BridgeConfig config);

  /// Starts `episode` (its path is the reference: front = start, back = goal; a one-node path
  /// is fine when there is no reference). A running episode is ended first, as a STOP. `seed`
  /// seeds every draw, as in EpisodeRunner::run. The actions of the episode are in `space`
  /// (agent::Agent::actionSpace; a space other than graph needs the world's scene).
  void reset(const Episode& episode, std::uint64_t seed, const std::string& agent_name = "session",
             agent::ActionSpace space = agent::ActionSpace::kGraph);
  /// Executes `action` (a candidate of observation(), or STOP; or a move of the episode's
  /// space). Returns false when the episode has ended (then record() is final). An action after
  /// the end is ignored.
  bool step(const agent::Action& action);

  /// Whether the episode has ended.
  bool done() const { return error_ || runner_.done(); }
  /// What the agent sees now (the last observation before the end).
  const agent::Observation& observation() const { return runner_.observation(); }
  /// The body's true pose now.
  PoseSample pose() const { return runner_.pose(); }
  /// The last executed action, or null before the first.
  const ActionRecord* lastAction() const;
  /// The episode record; complete once done().
  const EpisodeRecord& record() const { return error_ ? *error_ : runner_.record(); }
  const BridgeConfig& config() const { return runner_.config(); }
  const EmbodiedWorld& world() const { return world_; }

 private:
  /// Ends the episode as "error" with `what`.
  void fail(const Episode& episode, const std::string& agent_name, const char* what);

  const EmbodiedWorld& world_;
  EpisodeRunner runner_;
  // Set when the runner threw: the record of the failed episode.
  std::optional<EpisodeRecord> error_;
  Episode episode_;
  std::string agent_name_;
};

}  // namespace navbridge::bridge
