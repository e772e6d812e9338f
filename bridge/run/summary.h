#pragma once

// The summary of a run (summary.json): means of both metric families over its records, action
// outcomes, disagreements between discrete and continuous success (docs/eval.md).

#include <map>
#include <string>

namespace navbridge::bridge {

struct EvalOptions;

/// Means of a run, as written to summary.json.
struct EvalSummary {
  int episodes = 0;
  std::map<std::string, double> discrete;
  std::map<std::string, double> continuous;
  std::map<std::string, int> outcomes;  ///< action outcome -> count over all actions.
  int success_disagreements = 0;        ///< episodes with discrete success != continuous.
  std::map<std::string, int> disagreement_causes;
};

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

}  // namespace navbridge::bridge
