#include "bridge/run/summary.h"

#include <fmt/format.h>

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

// "SR 0 with NE < 3 m": the success distance d_th of docs/metrics.md.
constexpr double kFlagDistanceM = 3.0;

bool averagedWhereFinite(const std::string& metric) {
  return metric == "trajectory_length" || metric == "navigation_error" || metric == "oracle_error";
}

namespace {

// Adds one record's metrics to the sums of its family.
void addMetrics(const std::vector<std::pair<std::string, double>>& values,
                std::map<std::string, double>& sum, std::map<std::string, int>& count) {
  for (const auto& [k, v] : values) {
    if (std::isfinite(v)) {
      sum[k] += v;
      ++count[k];
    } else if (!averagedWhereFinite(k)) {
      sum[k] += 0.0;
      ++count[k];
    } else {
      sum.try_emplace(k, 0.0);
      count.try_emplace(k, 0);
    }
  }
}

void takeMeans(const std::map<std::string, double>& sum, const std::map<std::string, int>& count,
               int episodes, std::map<std::string, double>& means,
               std::map<std::string, int>& left_out) {
  for (const auto& [k, v] : sum) {
    const int n = count.at(k);
    if (n > 0) means[k] = v / n;
    if (n < episodes) left_out[k] = episodes - n;
  }
}

std::string firstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

}  // namespace

namespace {

// The summary of `records`, in the order given (instruction-id order).
EvalSummary summarizeRecords(const std::vector<const EpisodeRecord*>& records) {
  EvalSummary s;
  std::map<std::string, double> dsum;
  std::map<std::string, double> csum;
  std::map<std::string, int> dcount;
  std::map<std::string, int> ccount;
  for (const EpisodeRecord* record : records) {
    const EpisodeRecord& r = *record;
    ++s.episodes;
    addMetrics(metricValues(r.discrete), dsum, dcount);
    addMetrics(metricValues(r.continuous), csum, ccount);
    if (r.fell) ++s.fell;
    if (r.stuck) ++s.stuck;
    if (r.contacts > 0) ++s.collided;
    for (const auto& a : r.actions) {
      ++s.outcomes[std::string(actionOutcomeName(a.outcome))];
      if (a.off_graph) ++s.outcomes["off-graph"];
    }
    if (r.end == EpisodeEnd::kError) {
      ++s.outcomes["episode-error"];
      if (++s.errored <= EvalSummary::kListed)
        s.errored_episodes.push_back({r.instr_id, firstLine(r.error)});
    }
    if (!std::isfinite(r.discrete.navigation_error)) ++s.unreachable_discrete;
    const ContinuousMetrics& c = r.continuous;
    if (c.navigation_error_euclidean || !std::isfinite(c.navigation_error))
      ++s.unreachable_continuous;
    if (c.navigation_error_euclidean) {
      ++s.ne_euclidean;
      if (c.success < 0.5 && c.navigation_error < kFlagDistanceM &&
          ++s.near_without_path <= EvalSummary::kListed) {
        s.near_without_path_episodes.push_back(r.instr_id);
      }
    }
    const bool ds = r.discrete.success > 0.5;
    const bool cs = r.continuous.success > 0.5;
    if (ds != cs) {
      ++s.success_disagreements;
      ++s.disagreement_causes[r.first_failure.empty() ? "final-position" : r.first_failure];
    }
  }
  takeMeans(dsum, dcount, s.episodes, s.discrete, s.discrete_left_out);
  takeMeans(csum, ccount, s.episodes, s.continuous, s.continuous_left_out);
  return s;
}

}  // namespace

EvalSummary summarizeLines(const std::map<std::string, std::string>& lines,
                           const std::string& episodes_jsonl) {
  std::vector<EpisodeRecord> records;
  records.reserve(lines.size());
  for (const auto& [id, line] : lines)
    records.push_back(recordFromJson(line, episodes_jsonl + ": episode " + id));
  std::vector<const EpisodeRecord*> all;
  std::map<std::string, std::vector<const EpisodeRecord*>> by_scan;
  std::map<std::string, std::vector<const EpisodeRecord*>> by_split;
  for (const EpisodeRecord& r : records) {
    all.push_back(&r);
    by_scan[r.scan].push_back(&r);
    if (!r.split.empty()) by_split[r.split].push_back(&r);
  }
  EvalSummary s = summarizeRecords(all);
  const auto group = [](const std::vector<const EpisodeRecord*>& group_records) {
    const EvalSummary one = summarizeRecords(group_records);
    return ScanSummary{one.episodes,   one.errored,           one.discrete,
                       one.continuous, one.discrete_left_out, one.continuous_left_out};
  };
  for (const auto& [scan, scan_records] : by_scan) s.by_scan[scan] = group(scan_records);
  for (const auto& [split, split_records] : by_split) s.by_split[split] = group(split_records);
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
  o["action_space"] = options.action_space;
  if (options.action_space != "graph") {
    o["sliding"] = options.bridge.sliding;
    o["max_moves"] = options.bridge.max_moves;
  }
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
  const auto rate = [&](int count) {
    return s.episodes > 0 ? static_cast<double>(count) / s.episodes : 0.0;
  };
  const StuckConfig& st = options.bridge.stuck;
  o["episode_rates"] = {{"fall_rate", rate(s.fell)},
                        {"stuck_rate", rate(s.stuck)},
                        {"collision_rate", rate(s.collided)},
                        {"fell", s.fell},
                        {"stuck", s.stuck},
                        {"collided", s.collided},
                        {"fall_rule", {{"drop_m", options.bridge.controller.fall_drop_m}}},
                        {"stuck_rule",
                         {{"window_actions", st.window_actions},
                          {"distance_m", st.distance_m},
                          {"angle_deg", st.angle_rad * 180.0 / 3.141592653589793}}}};
  o["success_disagreements"] = {{"count", s.success_disagreements},
                                {"by_cause", s.disagreement_causes}};
  Json errored = Json::array();
  for (const auto& e : s.errored_episodes)
    errored.push_back({{"instr_id", e.instr_id}, {"error", e.message}});
  o["errored"] = {{"count", s.errored}, {"first", std::move(errored)}};
  o["unreachable"] = {{"discrete", s.unreachable_discrete},
                      {"continuous", s.unreachable_continuous}};
  o["left_out_of_means"] = {{"discrete", s.discrete_left_out},
                            {"continuous", s.continuous_left_out}};
  o["continuous_ne_euclidean"] = {
      {"count", s.ne_euclidean},
      {"sr0_ne_below_3m",
       {{"count", s.near_without_path}, {"first", s.near_without_path_episodes}}}};
  const auto groups = [](const std::map<std::string, ScanSummary>& by) {
    Json out = Json::object();
    for (const auto& [name, m] : by) {
      out[name] = {{"episodes", m.episodes},
                   {"errored", m.errored},
                   {"discrete", m.discrete},
                   {"continuous", m.continuous},
                   {"left_out_of_means",
                    {{"discrete", m.discrete_left_out}, {"continuous", m.continuous_left_out}}}};
    }
    return out;
  };
  o["by_scan"] = groups(s.by_scan);
  o["by_split"] = groups(s.by_split);
  return o.dump(2) + "\n";
}

namespace {

std::string row(const std::string& metric, const std::string& d, const std::string& c) {
  return fmt::format("{:<20} {:>14} {:>14}\n", metric, d, c);
}

// A mean as the table shows it; a distance left out of some episodes says over how many.
std::string cell(const std::map<std::string, double>& means, const std::map<std::string, int>& left,
                 const std::string& metric, int episodes) {
  const auto it = means.find(metric);
  const auto l = left.find(metric);
  const int out = l == left.end() ? 0 : l->second;
  if (it == means.end()) return out > 0 ? fmt::format("- (0/{})", episodes) : "-";
  if (out == 0) return fmt::format("{:.4f}", it->second);
  return fmt::format("{:.4f} ({}/{})", it->second, episodes - out, episodes);
}

}  // namespace

std::string evalSummaryText(const EvalSummary& s) {
  std::string t = row("metric", "discrete", "continuous");
  for (const char* m : {"success", "spl", "ndtw", "navigation_error", "trajectory_length"}) {
    t += row(m, cell(s.discrete, s.discrete_left_out, m, s.episodes),
             cell(s.continuous, s.continuous_left_out, m, s.episodes));
  }
  for (const char* m : {"oracle_success", "sdtw"}) {
    if (s.continuous.count(m))
      t += row(m, cell(s.discrete, s.discrete_left_out, m, s.episodes),
               cell(s.continuous, s.continuous_left_out, m, s.episodes));
  }
  t += row("collisions", "-", cell(s.continuous, s.continuous_left_out, "collisions", s.episodes));
  const auto share = [&](int n) {
    return s.episodes > 0 ? fmt::format("{:.4f}", static_cast<double>(n) / s.episodes)
                          : std::string("-");
  };
  t += row("fall rate", "-", share(s.fell));
  t += row("stuck rate", "-", share(s.stuck));
  t += row("collision rate", "-", share(s.collided));
  t += "rates and scores: mean over every episode, an errored or unreachable one counting 0;\n"
       "distances (NE, TL): mean over the episodes where finite, (n/N) when some are not\n";
  if (s.unreachable_discrete > 0 || s.unreachable_continuous > 0) {
    t += fmt::format(
        "goal unreachable: {} on the graph, {} for the body (no path from its final pose)\n",
        s.unreachable_discrete, s.unreachable_continuous);
  }
  if (s.ne_euclidean > 0) {
    t += fmt::format(
        "continuous navigation_error is the straight-line distance in {} episodes (no path for "
        "the body)\n",
        s.ne_euclidean);
  }
  if (s.near_without_path > 0) {
    t += fmt::format("SR 0 with NE < 3 m (straight-line distance, no path for the body): {}",
                     s.near_without_path);
    for (const auto& id : s.near_without_path_episodes) t += " " + id;
    if (s.near_without_path > EvalSummary::kListed) t += " ...";
    t += "\n";
  }
  t += fmt::format("episodes: {}; discrete and continuous success differ in {}\n", s.episodes,
                   s.success_disagreements);
  for (const auto& [cause, n] : s.disagreement_causes) t += fmt::format("  {:<20} {}\n", cause, n);
  t += "action outcomes:";
  for (const auto& [k, n] : s.outcomes) t += fmt::format(" {} {}", k, n);
  t += "\n";
  if (s.errored > 0) {
    t += fmt::format("errored: {} of {} episodes (scored as failures)\n", s.errored, s.episodes);
  }
  return t;
}

std::string erroredText(const EvalSummary& s, bool allow_errors) {
  if (s.errored == 0) return {};
  std::string t = fmt::format("navbridge: {} of {} episodes errored (scored as failures); {}:\n",
                              s.errored, s.episodes,
                              s.errored > static_cast<int>(s.errored_episodes.size())
                                  ? fmt::format("the first {}", s.errored_episodes.size())
                                  : std::string("each"));
  for (const auto& e : s.errored_episodes) t += fmt::format("  {}: {}\n", e.instr_id, e.message);
  t += allow_errors ? "navbridge: --allow-errors: exit status 0\n"
                    : "navbridge: exit status 1 (--allow-errors to accept errored episodes)\n";
  return t;
}

int evalExitStatus(const EvalSummary& s, bool allow_errors) {
  return s.errored > 0 && !allow_errors ? 1 : 0;
}

}  // namespace navbridge::bridge
