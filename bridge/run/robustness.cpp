#include "bridge/run/robustness.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bridge/episode/record.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/rng.h"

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
  const std::size_t n = per_episode.size();
  std::mt19937_64 rng(bootstrap_seed);
  // One set of resampled episode indices, shared by every metric.
  std::vector<std::vector<std::size_t>> samples(static_cast<std::size_t>(std::max(0, resamples)));
  for (auto& s : samples) {
    s.resize(n);
    for (auto& i : s) i = random::uniformIndex(rng, n);
  }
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
    for (const auto& s : samples) {
      const double b = meanOf(values[m], &s);
      if (std::isfinite(b)) boots.push_back(b);
    }
    if (boots.empty()) {
      e.lo = e.hi = e.mean;
    } else {
      std::sort(boots.begin(), boots.end());
      auto q = [&](double p) {
        const double pos = p * static_cast<double>(boots.size() - 1);
        const std::size_t i = static_cast<std::size_t>(std::floor(pos));
        const std::size_t j = std::min(i + 1, boots.size() - 1);
        return boots[i] + (boots[j] - boots[i]) * (pos - static_cast<double>(i));
      };
      e.lo = q(0.025);
      e.hi = q(0.975);
    }
    row.metrics[metrics[m]] = e;
  }
  return row;
}

void writeRobustnessTable(const std::vector<RobustnessRow>& rows, const std::string& out_dir) {
  fs::create_directories(out_dir);
  const auto& metrics = robustnessMetrics();
  std::string csv = "curve,model,level,seeds,episodes";
  for (const auto& m : metrics) csv += "," + m + "," + m + "_lo," + m + "_hi";
  csv += "\n";
  Json rows_json = Json::array();
  for (const auto& r : rows) {
    csv += fmt::format("{},{},{:g},{},{}", r.curve, r.model, r.level, r.seeds, r.episodes);
    Json j = {{"curve", r.curve},
              {"model", r.model},
              {"level", r.level},
              {"seeds", r.seeds},
              {"episodes", r.episodes}};
    Json mj = Json::object();
    for (const auto& m : metrics) {
      const MetricEstimate& e = r.metrics.at(m);
      csv += fmt::format(",{:.6g},{:.6g},{:.6g}", e.mean, e.lo, e.hi);
      mj[m] = {{"mean", e.mean}, {"ci95", {e.lo, e.hi}}};
    }
    j["metrics"] = std::move(mj);
    rows_json.push_back(std::move(j));
    csv += "\n";
  }
  std::ofstream(fs::path(out_dir) / "robustness.csv") << csv;
  Json o = {{"rows", rows_json},
            {"interval",
             "95% percentile bootstrap over episodes (all seeds of an episode "
             "resampled together), 1000 resamples"}};
  std::ofstream(fs::path(out_dir) / "robustness.json") << o.dump(2) << "\n";
}

namespace {

// A line chart: x = level, y = metric, one coloured curve per series, error bars, axes with
// ticks, a title and a legend. OpenCV's Hershey font; white background.
void plotChart(const std::string& path, const std::string& title, const std::string& x_label,
               const std::string& y_label,
               const std::vector<std::pair<std::string, std::vector<const RobustnessRow*>>>& series,
               const std::string& metric) {
  const int W = 720, H = 500, L = 80, R = 24, T = 68, B = 64;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double x_max = 0.0, y_min = 0.0, y_max = 0.0;
  bool first = true;
  for (const auto& [name, rows] : series) {
    for (const RobustnessRow* r : rows) {
      const MetricEstimate& e = r->metrics.at(metric);
      x_max = std::max(x_max, r->level);
      if (!std::isfinite(e.mean)) continue;
      if (first) {
        y_min = e.lo;
        y_max = e.hi;
        first = false;
      }
      y_min = std::min(y_min, e.lo);
      y_max = std::max(y_max, e.hi);
    }
  }
  const bool unit = metric.find("success") != std::string::npos ||
                    metric.find("spl") != std::string::npos ||
                    metric.find("ndtw") != std::string::npos;
  if (unit) {
    y_min = 0.0;
    y_max = 1.0;
  } else {
    y_min = std::min(0.0, y_min);
    y_max = y_max > y_min ? y_max * 1.1 : y_min + 1.0;
  }
  if (x_max <= 0.0) x_max = 1.0;
  auto px = [&](double x) { return L + static_cast<int>((W - L - R) * x / x_max); };
  auto py = [&](double y) {
    return H - B - static_cast<int>((H - T - B) * (y - y_min) / (y_max - y_min));
  };
  const cv::Scalar black(0, 0, 0), grey(210, 210, 210);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  for (int i = 0; i <= 5; ++i) {
    const double y = y_min + (y_max - y_min) * i / 5.0;
    cv::line(img, {L, py(y)}, {W - R, py(y)}, grey, 1);
    cv::putText(img, fmt::format("{:.2f}", y), {8, py(y) + 5}, font, 0.45, black, 1, cv::LINE_AA);
  }
  std::set<double> xs;
  for (const auto& [name, rows] : series)
    for (const RobustnessRow* r : rows) xs.insert(r->level);
  for (double x : xs) {
    cv::line(img, {px(x), H - B}, {px(x), H - B + 5}, black, 1);
    cv::putText(img, fmt::format("{:g}", x), {px(x) - 8, H - B + 22}, font, 0.45, black, 1,
                cv::LINE_AA);
  }
  cv::line(img, {L, H - B}, {W - R, H - B}, black, 1);
  cv::line(img, {L, T}, {L, H - B}, black, 1);
  cv::putText(img, title, {L, 26}, font, 0.65, black, 1, cv::LINE_AA);
  cv::putText(img, x_label, {W / 2 - 80, H - 16}, font, 0.5, black, 1, cv::LINE_AA);
  cv::putText(img, y_label, {8, T - 16}, font, 0.5, black, 1, cv::LINE_AA);
  const cv::Scalar colours[] = {{180, 119, 31}, {14, 127, 255},  {44, 160, 44},
                                {40, 39, 214},  {189, 103, 148}, {75, 86, 140}};
  int k = 0;
  for (const auto& [name, rows] : series) {
    const cv::Scalar c = colours[k % 6];
    cv::Point prev(-1, -1);
    for (const RobustnessRow* r : rows) {
      const MetricEstimate& e = r->metrics.at(metric);
      if (!std::isfinite(e.mean)) continue;
      const cv::Point p(px(r->level), py(e.mean));
      cv::line(img, {p.x, py(e.lo)}, {p.x, py(e.hi)}, c, 1, cv::LINE_AA);
      cv::line(img, {p.x - 4, py(e.lo)}, {p.x + 4, py(e.lo)}, c, 1, cv::LINE_AA);
      cv::line(img, {p.x - 4, py(e.hi)}, {p.x + 4, py(e.hi)}, c, 1, cv::LINE_AA);
      if (prev.x >= 0) cv::line(img, prev, p, c, 2, cv::LINE_AA);
      cv::circle(img, p, 4, c, cv::FILLED, cv::LINE_AA);
      prev = p;
    }
    const int ly = T + 16 + 20 * k;
    cv::line(img, {W - R - 200, ly - 4}, {W - R - 176, ly - 4}, c, 2, cv::LINE_AA);
    cv::putText(img, name, {W - R - 170, ly}, font, 0.45, black, 1, cv::LINE_AA);
    ++k;
  }
  if (!cv::imwrite(path, img)) throw InputError(path, "", "cannot write the plot");
}

}  // namespace

std::vector<std::string> writeRobustnessPlots(const std::vector<RobustnessRow>& rows,
                                              const std::string& out_dir) {
  const fs::path dir = fs::path(out_dir) / "plots";
  fs::create_directories(dir);
  std::vector<std::string> models;
  for (const auto& r : rows)
    if (r.model != "none" && std::find(models.begin(), models.end(), r.model) == models.end())
      models.push_back(r.model);
  std::vector<std::string> written;
  const std::map<std::string, std::string> labels = {{"success", "success rate (continuous)"},
                                                     {"spl", "SPL (continuous)"},
                                                     {"ndtw", "nDTW (continuous)"},
                                                     {"collisions", "collisions per episode"}};
  for (const auto& model : models) {
    std::vector<std::pair<std::string, std::vector<const RobustnessRow*>>> series;
    for (const auto& r : rows) {
      if (r.model != model && !(r.model == "none" && r.level == 0.0)) continue;
      auto it = std::find_if(series.begin(), series.end(),
                             [&](const auto& s) { return s.first == r.curve; });
      if (it == series.end()) {
        series.push_back({r.curve, {}});
        it = series.end() - 1;
      }
      it->second.push_back(&r);
    }
    for (auto& [name, rs] : series) {
      std::sort(rs.begin(), rs.end(),
                [](const RobustnessRow* a, const RobustnessRow* b) { return a->level < b->level; });
    }
    for (const auto& [metric, label] : labels) {
      const std::string path = (dir / (model + "_" + metric + ".png")).string();
      plotChart(path, label + " vs " + model + " noise", model + " noise multiplier", label, series,
                metric);
      written.push_back(path);
    }
  }
  return written;
}

}  // namespace navbridge::bridge
