#pragma once

// The summary of a run (summary.json): means of both metric families over its records, action
// outcomes, disagreements between discrete and continuous success, the episodes that errored
// and those whose goal was out of reach (docs/eval.md). Every rate and score is a mean over
// every episode, an errored or unreachable one counting 0; the rule for distances is in
// docs/metrics.md ("Summary means").

#include <map>
#include <string>
#include <vector>

namespace navbridge::bridge {

struct EvalOptions;

/// An episode that ended with end: error, and the first line of its message.
struct ErroredEpisode {
  std::string instr_id;
  std::string message;
};

/// The means of one group of a run's episodes, one scan's (summary.json's by_scan) or one
/// split's (by_split), as EvalSummary's.
struct ScanSummary {
  int episodes = 0;
  int errored = 0;
  std::map<std::string, double> discrete;
  std::map<std::string, double> continuous;
  std::map<std::string, int> discrete_left_out;
  std::map<std::string, int> continuous_left_out;
};

struct EvalSummary {
  /// How many errored episodes (and "SR 0 with NE < 3 m" ones) are listed by id.
  static constexpr int kListed = 10;

  int episodes = 0;
  /// Rates and scores over every episode (a non-finite one counts 0); distances (NE, OE, TL)
  /// over the episodes where they are finite (`left_out` counts the others).
  std::map<std::string, double> discrete;
  std::map<std::string, double> continuous;
  /// metric -> episodes left out of its mean (a non-finite distance: the goal is unreachable
  /// on the graph, or for the body in teleport mode without a scene); only non-zero counts.
  std::map<std::string, int> discrete_left_out;
  std::map<std::string, int> continuous_left_out;
  std::map<std::string, int> outcomes;  ///< action outcome -> count over all actions.
  /// Episodes that fell (EpisodeRecord::fell), were stuck (EpisodeRecord::stuck) and had at
  /// least one collision (contacts > 0); their shares of `episodes` are the fall, stuck and
  /// collision rates (docs/eval.md, "Fall and stuck").
  int fell = 0;
  int stuck = 0;
  int collided = 0;
  int success_disagreements = 0;  ///< episodes with discrete success != continuous.
  std::map<std::string, int> disagreement_causes;
  /// Episodes that ended with end: error (scored as failures), and the first kListed of them in
  /// instruction-id order.
  int errored = 0;
  std::vector<ErroredEpisode> errored_episodes;
  /// Episodes whose goal is unreachable: on the graph (discrete NE infinite), for the body (no
  /// path: the continuous NE is the straight-line distance, or infinite without a scene).
  int unreachable_discrete = 0;
  int unreachable_continuous = 0;
  /// Episodes whose continuous NE is the straight-line distance (navigation_error_euclidean).
  int ne_euclidean = 0;
  /// Of those, the ones with continuous success 0 and NE < 3 m ("SR 0 with NE < 3 m": near the
  /// goal in a straight line, with no path to it), and the first kListed ids.
  int near_without_path = 0;
  std::vector<std::string> near_without_path_episodes;
  /// The same means per scan (world), by scan id.
  std::map<std::string, ScanSummary> by_scan;
  /// The same means per split (the episode set a record came from, EpisodeRecord::split), by
  /// split name; records without one (older runs) are in none.
  std::map<std::string, ScanSummary> by_split;
};

/// Whether summaries average `metric` over the episodes where it is finite (the distances:
/// navigation_error, oracle_error, trajectory_length) rather than over every episode, a
/// non-finite value counting 0 (every rate, score and count); docs/metrics.md, "Summary means".
bool averagedWhereFinite(const std::string& metric);

/// The summary of `lines` (readRecordLines of the run's episodes.jsonl, named `episodes_jsonl`
/// in messages), summed in instruction-id order so that it does not depend on line order.
EvalSummary summarizeLines(const std::map<std::string, std::string>& lines,
                           const std::string& episodes_jsonl);

/// Reads RUN_DIR/episodes.jsonl and computes the summary (also used by resume and merge).
/// Records are summed in instruction-id order, so the summary does not depend on line order.
EvalSummary summarizeRun(const std::string& episodes_jsonl);
std::string evalSummaryJson(const EvalSummary& summary, const EvalOptions& options);
/// Writes RUN_DIR/summary.json atomically (a kill leaves the old file or the new, never half).
void writeSummary(const std::string& out_dir, const EvalSummary& summary,
                  const EvalOptions& options);

/// The table `navbridge eval` and `navbridge merge` print: the means of both families, how
/// the distance means were taken, the flagged episodes, outcomes and the errored episodes.
std::string evalSummaryText(const EvalSummary& summary);

/// What a run with errored episodes ends with: the count and the first messages, and whether
/// --allow-errors let it pass. Empty when no episode errored.
std::string erroredText(const EvalSummary& summary, bool allow_errors);

/// The exit status of `navbridge eval`: 1 when an episode errored and `allow_errors` is off,
/// else 0.
int evalExitStatus(const EvalSummary& summary, bool allow_errors);

}  // namespace navbridge::bridge
