#pragma once

// Scoring a submission against episodes on the navigation graphs (`navbridge score`).

#include <map>
#include <string>
#include <vector>

#include "bridge/graph/episodes.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/metrics/metrics.h"

namespace navbridge::bridge {

struct ScoreOptions {
  MetricOptions metrics;
  /// Score episodes that the submission lacks as failures (see ScoredEpisode::missing) instead
  /// of refusing the submission.
  bool allow_missing = false;
};

struct ScoredEpisode {
  std::string instr_id;
  std::string group;  ///< the episode file's name (or RxR split) it belongs to.
  EpisodeMetrics metrics;
  /// The submission had no trajectory for this episode. Its metrics are those of a failure:
  /// TL 0, NE = OE = d(start, goal), every rate and score 0, steps 0.
  bool missing = false;
};

/// Means of every metric over a set of episodes (success etc. are then rates in [0, 1]).
/// Infinite values (unreachable goals) are left out of the means of trajectory_length,
/// navigation_error and oracle_error and counted in `unreachable`.
struct MetricSummary {
  int episodes = 0;
  int missing = 0;
  int unreachable = 0;
  std::vector<double> means;  ///< one per metricNames(), in that order.

  /// The mean of the named metric; throws std::out_of_range for an unknown name.
  double mean(const std::string& metric) const;
};

struct ScoreResult {
  std::vector<ScoredEpisode> episodes;  ///< in episode-file order.
  MetricSummary overall;
  std::map<std::string, MetricSummary> groups;  ///< per episode file (or RxR split).
  int ignored_predictions = 0;                  ///< predictions whose instr_id matches no episode.
  int non_adjacent_moves = 0;  ///< consecutive predicted viewpoints that are not graph edges.
};

/// Scores `predictions` for `episodes`. Throws InputError for a prediction that starts away
/// from its episode's start, names an unknown or excluded viewpoint, or (unless allow_missing)
/// when episodes lack predictions — listing the first missing ids.
ScoreResult scoreSubmission(const NavGraphSet& graphs, const std::vector<Episode>& episodes,
                            const std::vector<Prediction>& predictions,
                            const std::string& predictions_source, const ScoreOptions& options);

/// Means of a list of episodes.
MetricSummary summarize(const std::vector<const ScoredEpisode*>& episodes);

/// The metric names, in output order (instr_id excluded).
const std::vector<std::string>& metricNames();
/// One per-episode JSON line: {"instr_id": ..., <metric>: value, ...}; infinity as null.
std::string episodeJsonLine(const ScoredEpisode& e);
/// The summary document written by `--summary`.
std::string summaryJson(const ScoreResult& result, const ScoreOptions& options);

}  // namespace navbridge::bridge
