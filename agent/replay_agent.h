#pragma once

// Agents that need no model: replay of a given viewpoint path, a seeded random walker, and a
// language-free walker (the baseline that shows what an instruction adds).

#include <random>
#include <set>
#include <string>
#include <vector>

#include "agent/agent.h"

namespace navbridge::agent {

/// Replays a viewpoint path (a reference path, or a prediction from a submission file): at each
/// step it moves to the next viewpoint of the path that differs from the current one, and stops
/// at the end of the path, or as soon as that viewpoint is not among the candidates (the path is
/// then not executable from where the agent is; `diverged()` says so).
class ReplayAgent : public Agent {
 public:
  explicit ReplayAgent(std::vector<std::string> path) : path_(std::move(path)) {}
  std::string name() const override { return "replay"; }
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;
  /// Whether the last episode stopped early because the next viewpoint was not a candidate.
  bool diverged() const { return diverged_; }

 private:
  std::vector<std::string> path_;
  std::size_t next_ = 0;
  bool diverged_ = false;
};

/// Moves to a uniformly random candidate, and stops with probability `stop_probability` at each
/// step (or when there is no candidate). Draws only from the episode's seed.
class RandomAgent : public Agent {
 public:
  explicit RandomAgent(double stop_probability = 0.1) : stop_probability_(stop_probability) {}
  std::string name() const override { return "random"; }
  void reset(const EpisodeStart& start) override { rng_.seed(start.seed); }
  Action act(const Observation& obs) override;

 private:
  double stop_probability_;
  std::mt19937_64 rng_;
};

/// Ignores the instruction: moves to the candidate closest to straight ahead (smallest
/// |rel_heading|, ties to the lower index) that it has not stood on in this episode, and stops
/// after `max_moves` moves or when every candidate has been visited. Deterministic.
class WalkerAgent : public Agent {
 public:
  explicit WalkerAgent(int max_moves = 6) : max_moves_(max_moves) {}
  std::string name() const override { return "walker"; }
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;

 private:
  int max_moves_;
  int moves_ = 0;
  std::set<std::string> visited_;
};

}  // namespace navbridge::agent
