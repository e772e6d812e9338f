#include "bridge/run/summary.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "bridge/episode/record.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/run_folder.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

EvalSummary summarizeLines(const std::map<std::string, std::string>& lines,
                           const std::string& episodes_jsonl) {
  EvalSummary s;
  std::map<std::string, double> dsum;
  std::map<std::string, double> csum;
  std::map<std::string, int> dcount;
  std::map<std::string, int> ccount;
  for (const auto& [id, line] : lines) {
    const EpisodeRecord r = recordFromJson(line, episodes_jsonl + ": episode " + id);
    ++s.episodes;
    // Null metrics (non-finite: an unreachable goal) are left out of the means.
    for (const auto& [k, v] : metricValues(r.discrete)) {
      if (std::isfinite(v)) {
        dsum[k] += v;
        ++dcount[k];
      }
    }
    for (const auto& [k, v] : metricValues(r.continuous)) {
      if (std::isfinite(v)) {
        csum[k] += v;
        ++ccount[k];
      }
    }
    for (const auto& a : r.actions) {
      ++s.outcomes[std::string(actionOutcomeName(a.outcome))];
      if (a.off_graph) ++s.outcomes["off-graph"];
    }
    if (r.end == EpisodeEnd::kError) ++s.outcomes["episode-error"];
    const bool ds = r.discrete.success > 0.5;
    const bool cs = r.continuous.success > 0.5;
    if (ds != cs) {
      ++s.success_disagreements;
      ++s.disagreement_causes[r.first_failure.empty() ? "final-position" : r.first_failure];
    }
  }
  for (const auto& [k, v] : dsum) s.discrete[k] = v / dcount[k];
  for (const auto& [k, v] : csum) s.continuous[k] = v / ccount[k];
  return s;
}

EvalSummary summarizeRun(const std::string& episodes_jsonl) {
  std::map<std::string, std::string> lines;
  readRecordLines(episodes_jsonl, lines);
  return summarizeLines(lines, episodes_jsonl);
}

void writeSummary(const std::string& out_dir, const EvalSummary& summary,
                  const EvalOptions& options) {
  const fs::path path = fs::path(out_dir) / "summary.json";
  const fs::path tmp = fs::path(out_dir) / "summary.json.tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << evalSummaryJson(summary, options);
    if (!out) throw InputError(tmp.string(), "", "write failed");
  }
  fs::rename(tmp, path);
}

std::string evalSummaryJson(const EvalSummary& s, const EvalOptions& options) {
  Json o = Json::object();
  o["episodes"] = s.episodes;
  o["mode"] = bridgeModeName(options.bridge.mode);
  o["agent"] = options.agent;
  o["robot"] = options.robot_name;
  o["seed"] = options.seed;
  if (!options.worlds.empty()) o["worlds"] = options.worlds;
  if (!options.robot_file.empty()) o["robot_file"] = options.robot_file;
  const NoiseConfig& n = options.bridge.noise;
  if (!n.off()) {
    o["noise"] = {{"profile", n.name}, {"actuation", n.actuation},       {"slip", n.slip},
                  {"drift", n.drift},  {"localisation", n.localisation}, {"start", n.start}};
  }
  o["discrete"] = s.discrete;
  o["continuous"] = s.continuous;
  o["outcomes"] = s.outcomes;
  o["success_disagreements"] = {{"count", s.success_disagreements},
                                {"by_cause", s.disagreement_causes}};
  return o.dump(2) + "\n";
}

}  // namespace navbridge::bridge
