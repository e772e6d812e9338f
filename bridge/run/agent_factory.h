#pragma once

// Agents by name, as `--agent` gives them to eval (and robustness): one parser, one place to
// add an agent kind.
//
//   oracle        follows the reference path, then the shortest path to the goal;
//   random        a uniformly chosen candidate (or STOP) at every step;
//   walker[:N]    language-free: straight ahead to unvisited nodes, STOP after N moves (6);
//   noisy:P       the oracle, with a wrong move at probability P;
//   replay:FILE   the trajectories of an R2R submission (one per episode);
//   dagger        the DAgger expert of MARVAL (agent/dagger_expert.h; also `expert`);
//   cmd:PROGRAM ARGS...    an external program over JSON lines (docs/agent-protocol.md),
//                 started directly with argv split on spaces (no quoting, no shell); a graph
//                 agent, or of the action space its hello names (protocol version 4);
//   cmd@S:PROGRAM ARGS...  the same with a per-step timeout of S seconds (default 30);
//   oracle-lowlevel[:R]    VLN-CE's shortest-path follower: FORWARD / TURN_LEFT / TURN_RIGHT
//                 along the geodesic, STOP within R m of the goal (0.5; agent/lowlevel_oracle.h);
//   oracle-waypoint[:R]    waypoints at the geodesic's corners, STOP within R m;
//   marval:CHECKPOINT      the MARVAL transformer (agent/marval/, `navbridge train`), which
//                 needs views: eval and robustness render them as it was trained.

#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "agent/agent.h"
#include "agent/external_agent.h"
#include "agent/graph_view.h"
#include "agent/marval/config.h"
#include "bridge/graph/episodes.h"

namespace navbridge::agent::marval {
struct Policy;
}

namespace navbridge::bridge {

/// Makes one agent per episode from an `--agent` spec. Construction parses the spec and loads
/// what it needs, and checks that every episode can be served, so bad input fails before any
/// episode runs. `make` is const and thread-safe: workers call it concurrently.
class AgentFactory {
 public:
  /// Throws InputError naming `--agent` (or the file) for a bad spec or missing data. An
  /// external agent (cmd:) runs in `processes` when given (externalProcesses of the same spec,
  /// whose first process may already have answered its hello), else in a pool of its own.
  AgentFactory(const std::string& spec, const std::vector<Episode>& episodes,
               std::shared_ptr<agent::AgentProcessPool> processes = nullptr);
  ~AgentFactory();
  AgentFactory(AgentFactory&&) noexcept;
  AgentFactory& operator=(AgentFactory&&) noexcept;

  /// A fresh agent for `episode`; `graph` (the episode's scan) must outlive it.
  std::unique_ptr<agent::Agent> make(const Episode& episode, const agent::GraphView& graph) const;
  const std::string& spec() const { return spec_; }

  /// The views an agent spec needs rendered (marval:CHECKPOINT reads them from the
  /// checkpoint), or nullopt when it needs none. InputError for an unreadable checkpoint.
  static std::optional<agent::marval::FeatureSettings> viewsNeeded(const std::string& spec);

  /// The action space of the agents the factory makes (agent::Agent::actionSpace); for an
  /// external agent, the one its hello names (starting its first process if none has started;
  /// ExternalAgentError when it cannot).
  agent::ActionSpace actionSpace() const;
  /// The action space of the agents of `spec`, without making one: graph for an external agent,
  /// whose hello names its space (externalProcesses, AgentProcessPool::requests).
  static agent::ActionSpace actionSpaceOf(const std::string& spec);
  /// The process pool of an external agent's spec (cmd:PROGRAM..., cmd@S:PROGRAM...), nothing
  /// started yet; null for other specs. InputError naming `--agent` for a bad spec.
  static std::shared_ptr<agent::AgentProcessPool> externalProcesses(const std::string& spec);

  /// The accepted forms, for --help and error messages.
  static const char* kHelp;

 private:
  enum class Kind {
    kOracle,
    kRandom,
    kWalker,
    kNoisy,
    kReplay,
    kDagger,
    kExternal,
    kMarval,
    kLowLevelOracle,
    kWaypointOracle
  };
  std::string spec_;
  Kind kind_ = Kind::kOracle;
  double noise_ = 0.0;
  int walker_moves_ = 6;
  double goal_radius_m_ = 0.5;  // the low-level and waypoint oracles' STOP radius
  std::unordered_map<std::string, std::vector<std::string>> replay_;
  // External agents: idle processes, shared by every agent the factory makes (one per worker).
  std::shared_ptr<agent::AgentProcessPool> pool_;
  std::shared_ptr<const agent::marval::Policy> policy_;
};

}  // namespace navbridge::bridge
