#include "bridge/run/robustness.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <tuple>

#include "bridge/episode/record.h"
#include "bridge/run/bootstrap.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

NoiseSweep parseNoiseSweep(const std::string& text, const std::string& source) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 >= text.size()) {
    throw InputError(source, "",
                     "expected MODEL=L0,L1,... (e.g. actuation=0,0.5,1,2), got '" + text + "'");
  }
  NoiseSweep s;
  s.model = text.substr(0, eq);
  if (s.model == "localization") s.model = "localisation";
  std::size_t start = eq + 1;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(item.c_str(), &stop);
    if (item.empty() || *stop != '\0' || !std::isfinite(v) || v < 0.0) {
      throw InputError(source, "",
                       "level '" + item + "' of " + s.model + " is not a multiplier >= 0");
    }
    if (std::find(s.levels.begin(), s.levels.end(), v) != s.levels.end()) {
      throw InputError(source, "", fmt::format("level {} of {} is given twice", item, s.model));
    }
    s.levels.push_back(v);
    start = end + 1;
  }
  if (std::find(s.levels.begin(), s.levels.end(), 0.0) == s.levels.end()) s.levels.push_back(0.0);
  std::sort(s.levels.begin(), s.levels.end());
  return s;
}

std::string levelName(const std::string& model, double level) {
  if (level == 0.0) return "none-0";
  return fmt::format("{}-{:g}", model, level);
}

const std::vector<std::string>& robustnessMetrics() {
  static const std::vector<std::string> m = {"success",          "spl",          "ndtw",
                                             "navigation_error", "collisions",   "discrete_success",
                                             "discrete_spl",     "discrete_ndtw"};
  return m;
}

namespace {

// The value of one of robustnessMetrics() in a record; NaN when the record has none.
double metricOf(const EpisodeRecord& record, const std::string& metric) {
  const bool discrete = metric.rfind("discrete_", 0) == 0;
  const std::string key = discrete ? metric.substr(9) : metric;
  for (const auto& [name, v] :
       discrete ? metricValues(record.discrete) : metricValues(record.continuous)) {
    if (name == key) return v;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

RobustnessRow aggregateLevel(const std::vector<std::string>& run_dirs, int resamples,
                             std::uint64_t bootstrap_seed) {
  RobustnessRow row;
  row.seeds = static_cast<int>(run_dirs.size());
  const auto& metrics = robustnessMetrics();
  // Per episode and metric: the sum and count over seeds.
  std::map<std::string, std::vector<std::pair<double, int>>> per_episode;
  for (const auto& dir : run_dirs) {
    const std::string path = (fs::path(dir) / "episodes.jsonl").string();
    for (const EpisodeRecord& r : readRecordFile(path)) {
      auto& acc = per_episode[r.instr_id];
      acc.resize(metrics.size(), {0.0, 0});
      for (std::size_t m = 0; m < metrics.size(); ++m) {
        const double v = metricOf(r, metrics[m]);
        if (std::isfinite(v)) {
          acc[m].first += v;
          acc[m].second += 1;
        }
      }
    }
  }
  row.episodes = static_cast<int>(per_episode.size());
  // values[m][e]: the episode's mean over seeds (NaN when it never had a value).
  std::vector<std::vector<double>> values(metrics.size());
  for (const auto& [id, acc] : per_episode) {
    for (std::size_t m = 0; m < metrics.size(); ++m) {
      values[m].push_back(acc[m].second ? acc[m].first / acc[m].second
                                        : std::numeric_limits<double>::quiet_NaN());
    }
  }
  // One set of resampled episodes, shared by every metric.
  const std::vector<std::vector<std::size_t>> samples =
      bootstrapDraws(per_episode.size(), resamples, bootstrap_seed);
  auto meanOf = [](const std::vector<double>& v, const std::vector<std::size_t>* idx) {
    double sum = 0.0;
    int count = 0;
    const std::size_t k = idx ? idx->size() : v.size();
    for (std::size_t i = 0; i < k; ++i) {
      const double x = v[idx ? (*idx)[i] : i];
      if (std::isfinite(x)) {
        sum += x;
        ++count;
      }
    }
    return count ? sum / count : std::numeric_limits<double>::quiet_NaN();
  };
  for (std::size_t m = 0; m < metrics.size(); ++m) {
    MetricEstimate e;
    e.mean = meanOf(values[m], nullptr);
    std::vector<double> boots;
    boots.reserve(samples.size());
    for (const auto& s : samples) boots.push_back(meanOf(values[m], &s));
    const BootstrapInterval ci = percentileInterval95(std::move(boots), e.mean);
    e.lo = ci.lo;
    e.hi = ci.hi;
    row.metrics[metrics[m]] = e;
  }
  return row;
}

std::vector<NoiseScale> noiseScales(const NoiseConfig& base, const std::string& model) {
  NoiseConfig probe;
  probe.multiplier(model, "model");  // throws for an unknown model
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  if (model == "actuation") {
    return {{"σ along/step", base.along_m.sigma, "m"},
            {"σ yaw/step", base.yaw_rad.sigma * kDeg, "°"}};
  }
  if (model == "slip") return {{"σ velocity", base.slip_linear_sigma * 100.0, "%"}};
  if (model == "drift") return {{"drift", base.drift_rad_per_m * kDeg, "°/m"}};
  if (model == "localisation") {
    return {{"σ x,y", base.localisation_position_sigma_m, "m"},
            {"σ yaw", base.localisation_yaw_sigma_rad * kDeg, "°"}};
  }
  return {{"radius", base.start_radius_m, "m"}, {"σ yaw", base.start_yaw_sigma_rad * kDeg, "°"}};
}

std::string noiseLevelText(const std::vector<NoiseScale>& scales, double level) {
  if (level == 0.0) return "no noise";
  std::string out;
  for (const NoiseScale& s : scales) {
    const bool tight = s.unit.rfind("°", 0) == 0;  // "10°", "9.2°/m"; else "0.4 m"
    out += fmt::format("{}{} {:.3g}{}{}", out.empty() ? "" : ", ", s.caption, s.per_level * level,
                       tight ? "" : " ", s.unit);
  }
  return out;
}

void sortRobustnessRows(std::vector<RobustnessRow>& rows,
                        const std::vector<std::string>& model_order) {
  auto rank = [&](const std::string& model) {
    if (model == "none") return -1;
    const auto it = std::find(model_order.begin(), model_order.end(), model);
    return it == model_order.end() ? static_cast<int>(model_order.size())
                                   : static_cast<int>(it - model_order.begin());
  };
  std::stable_sort(rows.begin(), rows.end(), [&](const RobustnessRow& a, const RobustnessRow& b) {
    return std::make_tuple(a.curve, rank(a.model), a.model, a.level) <
           std::make_tuple(b.curve, rank(b.model), b.model, b.level);
  });
}

namespace {

Json infoToJson(const RobustnessInfo& info) {
  Json sweeps = Json::array();
  for (const auto& sw : info.sweeps) {
    Json scales = Json::array();
    for (const auto& sc : sw.scales)
      scales.push_back({{"caption", sc.caption}, {"per_level", sc.per_level}, {"unit", sc.unit}});
    sweeps.push_back({{"model", sw.model}, {"levels", sw.levels}, {"scales", scales}});
  }
  return {{"agent", info.agent},
          {"worlds", info.worlds},
          {"connectivity", info.connectivity},
          {"episode_sets", info.episode_sets},
          {"episode_files", info.episode_files},
          {"max_episodes", info.max_episodes},
          {"max_actions", info.max_actions},
          {"modes", info.modes},
          {"robots", info.robots},
          {"seeds", info.seeds},
          {"noise_profile", info.noise_profile},
          {"sweeps", sweeps},
          {"command", info.command}};
}

std::vector<std::string> stringsOf(const JsonCursor& c) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < c.arraySize(); ++i) out.push_back(c[i].asString());
  return out;
}

double numberOrNaN(const JsonCursor& c) {
  return c.json().is_null() ? std::numeric_limits<double>::quiet_NaN() : c.asDouble();
}

}  // namespace

void writeRobustnessTable(const std::vector<RobustnessRow>& rows, const std::string& out_dir,
                          const RobustnessInfo& info) {
  fs::create_directories(out_dir);
  const auto& metrics = robustnessMetrics();
  std::string csv = "curve,model,level,seeds,episodes";
  for (const auto& m : metrics) csv += "," + m + "," + m + "_lo," + m + "_hi";
  csv += "\n";
  Json rows_json = Json::array();
  for (const auto& r : rows) {
    csv += fmt::format("{},{},{:g},{},{}", r.curve, r.model, r.level, r.seeds, r.episodes);
    Json j = {{"curve", r.curve}, {"model", r.model},       {"level", r.level},
              {"seeds", r.seeds}, {"episodes", r.episodes}, {"runs", r.runs}};
    for (const auto& sw : info.sweeps)
      if (sw.model == r.model || r.model == "none") j["noise"] = noiseLevelText(sw.scales, r.level);
    Json mj = Json::object();
    for (const auto& m : metrics) {
      const MetricEstimate& e = r.metrics.at(m);
      csv += fmt::format(",{:.17g},{:.17g},{:.17g}", e.mean, e.lo, e.hi);
      mj[m] = {{"mean", e.mean}, {"ci95", {e.lo, e.hi}}};
    }
    j["metrics"] = std::move(mj);
    rows_json.push_back(std::move(j));
    csv += "\n";
  }
  std::ofstream(fs::path(out_dir) / "robustness.csv") << csv;
  Json o = {{"rows", rows_json},
            {"settings", infoToJson(info)},
            {"interval",
             "95% percentile bootstrap over episodes (all seeds of an episode "
             "resampled together), 1000 resamples"}};
  std::ofstream(fs::path(out_dir) / "robustness.json") << o.dump(2) << "\n";
}

RobustnessTable readRobustnessTable(const std::string& out_dir) {
  const std::string path = (fs::path(out_dir) / "robustness.json").string();
  const Json j = parseJson(readFileText(path), path);
  const JsonCursor root(j, path);
  RobustnessTable t;
  const JsonCursor rows = root["rows"];
  for (std::size_t i = 0; i < rows.arraySize(); ++i) {
    const JsonCursor r = rows[i];
    RobustnessRow row;
    row.curve = r["curve"].asString();
    row.model = r["model"].asString();
    row.level = r["level"].asDouble();
    row.seeds = static_cast<int>(r["seeds"].asInt());
    row.episodes = static_cast<int>(r["episodes"].asInt());
    if (r.has("runs")) row.runs = stringsOf(r["runs"]);
    const JsonCursor m = r["metrics"];
    m.expectObject();
    for (const auto& item : m.json().items()) {
      const JsonCursor e = m[item.key()];
      MetricEstimate est;
      est.mean = numberOrNaN(e["mean"]);
      est.lo = numberOrNaN(e["ci95"][0]);
      est.hi = numberOrNaN(e["ci95"][1]);
      row.metrics[item.key()] = est;
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const auto& name : robustnessMetrics())
      if (!row.metrics.count(name)) row.metrics[name] = {nan, nan, nan};
    t.rows.push_back(std::move(row));
  }
  if (root.has("settings")) {
    t.has_info = true;
    const JsonCursor s = root["settings"];
    RobustnessInfo& info = t.info;
    info.agent = s["agent"].asString();
    info.worlds = stringsOf(s["worlds"]);
    info.connectivity = s["connectivity"].asString();
    info.episode_sets = stringsOf(s["episode_sets"]);
    info.episode_files = stringsOf(s["episode_files"]);
    info.max_episodes = static_cast<int>(s["max_episodes"].asInt());
    info.max_actions = static_cast<int>(s["max_actions"].asInt());
    info.modes = stringsOf(s["modes"]);
    info.robots = stringsOf(s["robots"]);
    info.seeds = static_cast<int>(s["seeds"].asInt());
    info.noise_profile = s["noise_profile"].asString();
    info.command = s["command"].asString();
    const JsonCursor sweeps = s["sweeps"];
    for (std::size_t i = 0; i < sweeps.arraySize(); ++i) {
      RobustnessSweepInfo sw;
      sw.model = sweeps[i]["model"].asString();
      const JsonCursor levels = sweeps[i]["levels"];
      for (std::size_t k = 0; k < levels.arraySize(); ++k)
        sw.levels.push_back(levels[k].asDouble());
      const JsonCursor scales = sweeps[i]["scales"];
      for (std::size_t k = 0; k < scales.arraySize(); ++k) {
        sw.scales.push_back({scales[k]["caption"].asString(), scales[k]["per_level"].asDouble(),
                             scales[k]["unit"].asString()});
      }
      info.sweeps.push_back(std::move(sw));
    }
  }
  return t;
}

}  // namespace navbridge::bridge
