#include "bridge/run/comparison.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "bridge/episode/record.h"
#include "bridge/run/bootstrap.h"
#include "bridge/run/run_folder.h"
#include "bridge/run/summary.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The rows of the table, in order: the continuous family's VLN-CE metrics, then VLN-PE's rates.
struct RowSpec {
  const char* name;
  const char* family;
  const char* key;
};
constexpr RowSpec kRows[] = {
    {"SR", "continuous", "success"},
    {"SPL", "continuous", "spl"},
    {"NE (m)", "continuous", "navigation_error"},
    {"TL (m)", "continuous", "trajectory_length"},
    {"nDTW", "continuous", "ndtw"},
    {"SDTW", "continuous", "sdtw"},
    {"OSR", "continuous", "oracle_success"},
    {"fall rate", "episode_rates", "fall_rate"},
    {"stuck rate", "episode_rates", "stuck_rate"},
    {"collision rate", "episode_rates", "collision_rate"},
    {"collisions / episode", "continuous", "collisions"},
};

// Only the mode, and the controller file that drives the body in it, may differ.
const std::set<std::string> kMayDiffer = {"mode", "controller"};

// A finished eval run's files.
struct RunFiles {
  std::string dir;
  std::string summary_path;
  std::string jsonl;
  Json summary;
  RunSettings settings;
  bool has_run_json = false;
  std::vector<EpisodeRecord> records;  // in instruction-id order, as summaries sum them
};

RunFiles readFinishedRun(const std::string& dir) {
  RunFiles r;
  r.dir = dir;
  if (!fs::is_directory(dir)) throw InputError(dir, "", "not a folder");
  r.summary_path = (fs::path(dir) / "summary.json").string();
  r.jsonl = (fs::path(dir) / "episodes.jsonl").string();
  if (!fs::exists(r.jsonl)) throw InputError(r.jsonl, "", "missing: not an eval run folder");
  if (!fs::exists(r.summary_path)) {
    throw InputError(r.summary_path, "",
                     "missing: the run has not finished (resume it first with navbridge eval "
                     "--resume)");
  }
  r.summary = parseJson(readFileText(r.summary_path), r.summary_path);
  if (!r.summary.is_object() || !r.summary.contains("mode") || !r.summary["mode"].is_string())
    throw InputError(r.summary_path, "mode", "missing: not the summary of an eval run");
  r.records = readRecordFile(r.jsonl);
  std::stable_sort(
      r.records.begin(), r.records.end(),
      [](const EpisodeRecord& x, const EpisodeRecord& y) { return x.instr_id < y.instr_id; });
  const Json episodes = r.summary.value("episodes", Json());
  if (!episodes.is_number_integer() ||
      episodes.get<long long>() != static_cast<long long>(r.records.size())) {
    throw InputError(r.summary_path, "episodes",
                     fmt::format("{}, but {} holds {} records: the run is unfinished (a resume "
                                 "in progress, or stopped); finish it with navbridge eval --resume",
                                 episodes.dump(), r.jsonl, r.records.size()));
  }
  r.has_run_json = readRunSettings(dir, r.settings);
  return r;
}

std::string shown(const std::string& v) { return v.empty() ? "(none)" : "'" + v + "'"; }
std::string shown(const Json& v) { return v.is_null() ? "(none)" : v.dump(); }

// Refuses runs whose settings differ in more than the mode (and the controller file); returns
// the settings that differ.
std::vector<std::string> checkSettings(const RunFiles& a, const RunFiles& b) {
  const std::string why =
      ": only the mode (and the controller file) may differ between compared runs";
  // summary.json's settings, which every eval run has (a merged run has no run.json).
  for (const char* key : {"agent", "robot", "seed", "action_space", "sliding", "max_moves", "noise",
                          "worlds", "robot_file"}) {
    const Json x = a.summary.value(key, Json());
    const Json y = b.summary.value(key, Json());
    if (x != y) {
      throw InputError(b.summary_path, key,
                       shown(y) + " here, " + shown(x) + " in " + a.summary_path + why);
    }
  }
  std::vector<std::string> differing;
  if (a.summary["mode"] != b.summary["mode"]) differing.push_back("mode");
  if (!a.has_run_json || !b.has_run_json) return differing;
  std::set<std::string> keys;
  for (const auto& [k, v] : a.settings) keys.insert(k);
  for (const auto& [k, v] : b.settings) keys.insert(k);
  const std::string a_json = (fs::path(a.dir) / "run.json").string();
  const std::string b_json = (fs::path(b.dir) / "run.json").string();
  for (const auto& k : keys) {
    const auto x = a.settings.find(k);
    const auto y = b.settings.find(k);
    const std::string vx = x == a.settings.end() ? "" : x->second;
    const std::string vy = y == b.settings.end() ? "" : y->second;
    if (vx == vy || k == "mode") continue;
    if (!kMayDiffer.count(k))
      throw InputError(b_json, k, shown(vy) + " here, " + shown(vx) + " in " + a_json + why);
    differing.push_back(k);
  }
  return differing;
}

// Refuses runs of different episodes: ids, scans, reference paths.
void checkEpisodes(const RunFiles& a, const RunFiles& b) {
  std::map<std::string, const EpisodeRecord*> of_b;
  for (const EpisodeRecord& r : b.records) of_b.emplace(r.instr_id, &r);
  std::set<std::string> in_a;
  const std::string counts = fmt::format(
      " ({} episodes there, {} here): only runs of the same "
      "episodes can be compared",
      a.records.size(), b.records.size());
  for (const EpisodeRecord& r : a.records) {
    in_a.insert(r.instr_id);
    const auto it = of_b.find(r.instr_id);
    if (it == of_b.end()) {
      throw InputError(b.jsonl, "instr_id " + r.instr_id,
                       "missing here, but in " + a.jsonl + counts);
    }
    const EpisodeRecord& o = *it->second;
    if (o.scan != r.scan) {
      throw InputError(b.jsonl, "instr_id " + r.instr_id,
                       "scan '" + o.scan + "' here, '" + r.scan + "' in " + a.jsonl +
                           ": only runs of the same episodes can be compared");
    }
    if (o.reference_path != r.reference_path) {
      throw InputError(b.jsonl, "instr_id " + r.instr_id,
                       "its reference path differs from the one in " + a.jsonl +
                           ": only runs of the same episodes can be compared");
    }
  }
  for (const EpisodeRecord& r : b.records) {
    if (!in_a.count(r.instr_id)) {
      throw InputError(b.jsonl, "instr_id " + r.instr_id, "not in " + a.jsonl + counts);
    }
  }
}

// An episode's value of a row, as the summaries average it: a rate or score that is not finite
// counts 0, a distance that is not finite is left out (NaN), as is a metric the record lacks.
double episodeValue(const EpisodeRecord& r, const RowSpec& row) {
  const std::string key = row.key;
  if (key == "fall_rate") return r.fell ? 1.0 : 0.0;
  if (key == "stuck_rate") return r.stuck ? 1.0 : 0.0;
  if (key == "collision_rate") return r.contacts > 0 ? 1.0 : 0.0;
  for (const auto& [k, v] : metricValues(r.continuous)) {
    if (k != key) continue;
    if (std::isfinite(v)) return v;
    return averagedWhereFinite(key) ? kNaN : 0.0;
  }
  return kNaN;
}

// summary.json's number for a row, or NaN when it has none.
double summaryValue(const Json& summary, const RowSpec& row) {
  const Json v = summary.contains(row.family) && summary[row.family].is_object()
                     ? summary[row.family].value(row.key, Json())
                     : Json();
  return v.is_number() ? v.get<double>() : kNaN;
}

struct Sum {
  double sum = 0.0;
  int count = 0;
  void add(double v) {
    if (std::isfinite(v)) {
      sum += v;
      ++count;
    }
  }
  void add(const Sum& o) {
    sum += o.sum;
    count += o.count;
  }
  double mean() const { return count > 0 ? sum / count : kNaN; }
};

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(); }

}  // namespace

std::string comparedModeName(const std::string& mode) {
  return mode == "teleport" ? "teleport (flash)" : mode;
}

RunComparison compareRuns(const std::string& run_a, const std::string& run_b, int resamples,
                          std::uint64_t bootstrap_seed) {
  const RunFiles a = readFinishedRun(run_a);
  const RunFiles b = readFinishedRun(run_b);
  RunComparison c;
  c.differing = checkSettings(a, b);
  c.settings_from_run_json = a.has_run_json && b.has_run_json;
  checkEpisodes(a, b);
  const auto run = [](const RunFiles& f) {
    ComparedRun r;
    r.dir = f.dir;
    r.mode = f.summary["mode"].get<std::string>();
    r.episodes = static_cast<int>(f.records.size());
    for (const EpisodeRecord& e : f.records) r.errored += e.end == EpisodeEnd::kError ? 1 : 0;
    return r;
  };
  c.a = run(a);
  c.b = run(b);
  c.resamples = resamples;
  c.bootstrap_seed = bootstrap_seed;

  // The paths: an R2R path's instructions (a VLN-CE trajectory's episodes) share the scan and
  // the reference path, and are resampled together. Both runs hold the same episodes in the
  // same (instruction-id) order.
  std::map<std::string, std::size_t> path_of;
  std::vector<std::size_t> episode_path;
  for (const EpisodeRecord& r : a.records) {
    std::string key = r.scan;
    for (const auto& node : r.reference_path) key += "\n" + node;
    if (r.reference_path.empty()) key += "\n\n" + r.instr_id;  // no path: an episode of its own
    episode_path.push_back(path_of.emplace(key, path_of.size()).first->second);
  }
  c.paths = static_cast<int>(path_of.size());
  const std::vector<std::vector<std::size_t>> draws =
      bootstrapDraws(path_of.size(), resamples, bootstrap_seed);

  for (const RowSpec& spec : kRows) {
    ComparisonRow row;
    row.name = spec.name;
    row.family = spec.family;
    row.key = spec.key;
    row.a = summaryValue(a.summary, spec);
    row.b = summaryValue(b.summary, spec);
    row.recorded = std::isfinite(row.a) && std::isfinite(row.b);
    if (!row.recorded) {  // each run's number as it is, no difference
      c.rows.push_back(row);
      continue;
    }
    // Per path, each run's sum and count; the whole run's means must be summary.json's.
    std::vector<Sum> path_a(path_of.size());
    std::vector<Sum> path_b(path_of.size());
    Sum all_a;
    Sum all_b;
    for (std::size_t i = 0; i < a.records.size(); ++i) {
      const double va = episodeValue(a.records[i], spec);
      const double vb = episodeValue(b.records[i], spec);
      path_a[episode_path[i]].add(va);
      path_b[episode_path[i]].add(vb);
      all_a.add(va);
      all_b.add(vb);
    }
    const auto checkMean = [&](const RunFiles& f, const Sum& sum, double summary_value) {
      if (std::abs(sum.mean() - summary_value) <= 1e-9 * std::max(1.0, std::abs(summary_value)))
        return;
      throw InputError(f.summary_path, std::string(spec.family) + "." + spec.key,
                       fmt::format("{:.17g}, but the records of {} give {:.17g}: the files are "
                                   "not those of one finished run (rerun it, or finish it with "
                                   "navbridge eval --resume)",
                                   summary_value, f.jsonl, sum.mean()));
    };
    checkMean(a, all_a, row.a);
    checkMean(b, all_b, row.b);
    row.a_episodes = all_a.count;
    row.b_episodes = all_b.count;
    row.diff = row.b - row.a;
    std::vector<double> stats;
    stats.reserve(draws.size());
    for (const auto& draw : draws) {
      Sum sa;
      Sum sb;
      for (std::size_t p : draw) {
        sa.add(path_a[p]);
        sb.add(path_b[p]);
      }
      stats.push_back(sb.mean() - sa.mean());
    }
    const BootstrapInterval ci = percentileInterval95(std::move(stats), row.diff);
    row.lo = ci.lo;
    row.hi = ci.hi;
    c.rows.push_back(row);
  }
  return c;
}

std::string comparisonJson(const RunComparison& c) {
  const auto run = [](const ComparedRun& r) {
    return Json{{"dir", fs::absolute(r.dir).lexically_normal().string()},
                {"mode", r.mode},
                {"label", comparedModeName(r.mode)},
                {"episodes", r.episodes},
                {"errored", r.errored}};
  };
  Json o = Json::object();
  o["run_a"] = run(c.a);
  o["run_b"] = run(c.b);
  o["episodes"] = c.a.episodes;
  o["paths"] = c.paths;
  o["settings_checked_from"] = c.settings_from_run_json ? "run.json" : "summary.json";
  o["differing_settings"] = c.differing;
  o["interval"] = {{"level", 0.95},
                   {"method",
                    "percentile bootstrap over paths, paired (one draw of paths "
                    "resamples both runs)"},
                   {"resamples", c.resamples},
                   {"seed", c.bootstrap_seed}};
  Json rows = Json::array();
  for (const ComparisonRow& r : c.rows) {
    rows.push_back({{"name", r.name},
                    {"summary_key", r.family + "." + r.key},
                    {"recorded", r.recorded},
                    {"a", number(r.a)},
                    {"b", number(r.b)},
                    {"difference", number(r.diff)},
                    {"lo", number(r.lo)},
                    {"hi", number(r.hi)},
                    {"a_episodes", r.a_episodes},
                    {"b_episodes", r.b_episodes}});
  }
  o["metrics"] = std::move(rows);
  return o.dump(2) + "\n";
}

}  // namespace navbridge::bridge
