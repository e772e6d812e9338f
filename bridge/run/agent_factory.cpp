#include "bridge/run/agent_factory.h"

#include <cstdlib>

#include "agent/dagger_expert.h"
#include "agent/lowlevel_oracle.h"
#include "agent/marval_loader.h"
#include "agent/oracle_agent.h"
#include "agent/replay_agent.h"
#include "sim/core/error.h"

namespace navbridge::bridge {

const char* AgentFactory::kHelp =
    "oracle, random, walker (language-free: straight ahead to unvisited nodes, stops after 6 "
    "moves; walker:N after N), noisy:P (the oracle with a wrong move at probability P), "
    "replay:FILE (an "
    "R2R submission), dagger (MARVAL's DAgger expert; also expert) or cmd:PROGRAM ARGS... (an "
    "external agent over JSON lines, docs/agent-protocol.md, in the graph action space or the one "
    "its hello names: lowlevel, waypoint or command; cmd@S:... sets a per-step timeout of S "
    "seconds, default 30), oracle-lowlevel[:R] (VLN-CE's shortest-path follower in the "
    "lowlevel action space: FORWARD / TURN_LEFT / TURN_RIGHT, STOP within R m of the goal, "
    "default 0.5), oracle-waypoint[:R] (the same with waypoints) or marval:CHECKPOINT (the MARVAL "
    "transformer, e.g. "
    "agent/models/marval_tiny.pt; views are rendered for it, docs/marval.md)";

std::optional<agent::marval::FeatureSettings> AgentFactory::viewsNeeded(const std::string& spec) {
  if (spec.rfind("marval:", 0) != 0) return std::nullopt;
  const auto& marval = agent::marval::marvalLibrary();
  return marval.policy_features(*marval.load_policy(spec.substr(7)));
}

std::shared_ptr<agent::AgentProcessPool> AgentFactory::externalProcesses(const std::string& spec) {
  if (spec.rfind("cmd:", 0) != 0 && spec.rfind("cmd@", 0) != 0) return nullptr;
  const std::size_t colon = spec.find(':');
  agent::ExternalAgentOptions options;
  if (spec[3] == '@') {
    const std::string t =
        spec.substr(4, colon == std::string::npos ? std::string::npos : colon - 4);
    char* end = nullptr;
    options.step_timeout_s = std::strtod(t.c_str(), &end);
    if (colon == std::string::npos || t.empty() || *end != '\0' ||
        !(options.step_timeout_s > 0.0 && options.step_timeout_s < 1e6)) {
      throw InputError("--agent", "",
                       "cmd@S:PROGRAM needs a timeout S in seconds (> 0), got " + spec);
    }
  }
  options.argv = agent::splitCommandLine(spec.substr(colon + 1));
  if (options.argv.empty()) throw InputError("--agent", "", "cmd:PROGRAM needs a program");
  return std::make_shared<agent::AgentProcessPool>(std::move(options));
}

AgentFactory::AgentFactory(const std::string& spec, const std::vector<Episode>& episodes,
                           std::shared_ptr<agent::AgentProcessPool> processes)
    : spec_(spec) {
  const auto oracleRadius = [&](std::size_t prefix) {
    if (spec.size() == prefix) return;
    const std::string r = spec.substr(prefix + 1);
    char* end = nullptr;
    goal_radius_m_ = std::strtod(r.c_str(), &end);
    if (spec[prefix] != ':' || r.empty() || *end != '\0' ||
        !(goal_radius_m_ > 0.0 && goal_radius_m_ <= 100.0)) {
      throw InputError("--agent", "",
                       spec.substr(0, prefix) +
                           ":R needs a goal radius R in metres in (0, 100], "
                           "got " +
                           spec);
    }
  };
  if (spec == "oracle") {
    kind_ = Kind::kOracle;
  } else if (spec.rfind("oracle-lowlevel", 0) == 0) {
    kind_ = Kind::kLowLevelOracle;
    oracleRadius(15);
  } else if (spec.rfind("oracle-waypoint", 0) == 0) {
    kind_ = Kind::kWaypointOracle;
    oracleRadius(15);
  } else if (spec == "random") {
    kind_ = Kind::kRandom;
  } else if (spec == "walker" || spec.rfind("walker:", 0) == 0) {
    kind_ = Kind::kWalker;
    if (spec != "walker") {
      const std::string n = spec.substr(7);
      char* end = nullptr;
      const long moves = std::strtol(n.c_str(), &end, 10);
      if (n.empty() || *end != '\0' || moves < 1 || moves > 1000) {
        throw InputError("--agent", "", "walker:N needs a number of moves N in 1..1000, got " + n);
      }
      walker_moves_ = static_cast<int>(moves);
    }
  } else if (spec.rfind("noisy:", 0) == 0) {
    kind_ = Kind::kNoisy;
    char* end = nullptr;
    const std::string p = spec.substr(6);
    noise_ = std::strtod(p.c_str(), &end);
    if (p.empty() || *end != '\0' || !(noise_ >= 0.0 && noise_ <= 1.0)) {
      throw InputError("--agent", "", "noisy:P needs a probability P in [0, 1], got " + p);
    }
  } else if (spec.rfind("replay:", 0) == 0) {
    kind_ = Kind::kReplay;
    const std::string file = spec.substr(7);
    for (auto& p : loadPredictions(file)) replay_[p.instr_id] = std::move(p.viewpoints);
    for (const auto& e : episodes) {
      if (!replay_.count(e.instr_id)) {
        throw InputError(file, "", "no trajectory for episode " + e.instr_id);
      }
    }
  } else if (spec == "dagger" || spec == "expert") {
    kind_ = Kind::kDagger;
  } else if (spec.rfind("cmd:", 0) == 0 || spec.rfind("cmd@", 0) == 0) {
    kind_ = Kind::kExternal;
    pool_ = processes ? std::move(processes) : externalProcesses(spec);
  } else if (spec.rfind("marval:", 0) == 0) {
    kind_ = Kind::kMarval;
    if (spec.size() == 7) throw InputError("--agent", "", "marval:CHECKPOINT needs a file");
    const auto& marval = agent::marval::marvalLibrary();
    policy_ = marval.load_policy(spec.substr(7));
    // The workers run episodes side by side; a thread each is the fastest (threads.h).
    marval.set_compute_threads(1, 1);
  } else {
    throw InputError("--agent", "",
                     "expected oracle, random, walker, noisy:P, replay:FILE, dagger, cmd:PROGRAM, "
                     "oracle-lowlevel[:R], oracle-waypoint[:R] or marval:CHECKPOINT, got " +
                         spec);
  }
}

AgentFactory::~AgentFactory() = default;
AgentFactory::AgentFactory(AgentFactory&&) noexcept = default;
AgentFactory& AgentFactory::operator=(AgentFactory&&) noexcept = default;

std::unique_ptr<agent::Agent> AgentFactory::make(const Episode& episode,
                                                 const agent::GraphView& graph) const {
  switch (kind_) {
    case Kind::kOracle:
      return std::make_unique<agent::OracleAgent>(graph, episode.path);
    case Kind::kRandom:
      return std::make_unique<agent::RandomAgent>();
    case Kind::kWalker:
      return std::make_unique<agent::WalkerAgent>(walker_moves_);
    case Kind::kNoisy:
      return std::make_unique<agent::NoisyOracleAgent>(graph, episode.path, noise_);
    case Kind::kReplay:
      return std::make_unique<agent::ReplayAgent>(replay_.at(episode.instr_id));
    case Kind::kDagger:
      return std::make_unique<agent::DaggerExpertAgent>(graph, episode.path);
    case Kind::kExternal:
      return std::make_unique<agent::ExternalAgent>(pool_, episode.path);
    case Kind::kMarval:
      return agent::marval::marvalLibrary().make_agent(policy_);
    case Kind::kLowLevelOracle:
      return std::make_unique<agent::LowLevelOracleAgent>(goal_radius_m_);
    case Kind::kWaypointOracle:
      return std::make_unique<agent::WaypointOracleAgent>(goal_radius_m_);
  }
  return nullptr;
}

agent::ActionSpace AgentFactory::actionSpace() const {
  return kind_ == Kind::kExternal ? pool_->requests().space : actionSpaceOf(spec_);
}

agent::ActionSpace AgentFactory::actionSpaceOf(const std::string& spec) {
  if (spec.rfind("oracle-lowlevel", 0) == 0) return agent::ActionSpace::kLowLevel;
  if (spec.rfind("oracle-waypoint", 0) == 0) return agent::ActionSpace::kWaypoint;
  return agent::ActionSpace::kGraph;
}

}  // namespace navbridge::bridge
