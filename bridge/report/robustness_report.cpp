#include "bridge/report/robustness_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "bridge/report/report.h"
#include "sim/core/error.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

const std::vector<std::string>& robustnessPlotMetrics() {
  static const std::vector<std::string> m = {"success", "spl", "ndtw", "collisions",
                                             "navigation_error"};
  return m;
}

namespace {

const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};

struct MetricInfo {
  const char* title;
  const char* axis;
  bool rate;          // in [0, 1]
  bool has_discrete;  // robustnessMetrics() has discrete_<metric>
};

MetricInfo metricInfo(const std::string& metric) {
  if (metric == "success") return {"Success rate", "success rate", true, true};
  if (metric == "spl") return {"SPL", "SPL", true, true};
  if (metric == "ndtw") return {"nDTW", "nDTW", true, true};
  if (metric == "collisions") return {"Collisions", "collisions per episode", false, false};
  return {"Navigation error", "navigation error (m)", false, false};
}

const RobustnessSweepInfo* sweepOf(const RobustnessTable& t, const std::string& model) {
  for (const auto& sw : t.info.sweeps)
    if (sw.model == model) return &sw;
  return nullptr;
}

bool isKinematic(const std::string& curve) { return curve.rfind("kinematic/", 0) == 0; }

// The curves in table order.
std::vector<std::string> curvesOf(const RobustnessTable& t) {
  std::vector<std::string> out;
  for (const auto& r : t.rows)
    if (std::find(out.begin(), out.end(), r.curve) == out.end()) out.push_back(r.curve);
  return out;
}

// The swept models: --sweep order, then any other model of the rows.
std::vector<std::string> modelsOf(const RobustnessTable& t) {
  std::vector<std::string> out;
  for (const auto& sw : t.info.sweeps) out.push_back(sw.model);
  for (const auto& r : t.rows)
    if (r.model != "none" && std::find(out.begin(), out.end(), r.model) == out.end())
      out.push_back(r.model);
  return out;
}

// The rows of `curve` for `model`: the noise-free row, then the model's, by level.
std::vector<const RobustnessRow*> curveRows(const RobustnessTable& t, const std::string& curve,
                                            const std::string& model) {
  std::vector<const RobustnessRow*> out;
  for (const auto& r : t.rows)
    if (r.curve == curve && (r.model == "none" || r.model == model)) out.push_back(&r);
  std::stable_sort(out.begin(), out.end(), [](const RobustnessRow* a, const RobustnessRow* b) {
    return (a->model != "none") < (b->model != "none") ||
           ((a->model != "none") == (b->model != "none") && a->level < b->level);
  });
  return out;
}

std::string fmt3(double v) { return std::isfinite(v) ? fmt::format("{:.3f}", v) : "-"; }

// "0.512 ± 0.031" (half the interval's width), the interval itself as a tooltip.
std::string estimateCell(const MetricEstimate& e) {
  if (!std::isfinite(e.mean)) return "<td>-</td>";
  const double half = 0.5 * (e.hi - e.lo);
  return fmt::format("<td title=\"95 % interval [{}, {}]\">{} ± {}</td>", fmt3(e.lo), fmt3(e.hi),
                     fmt3(e.mean), fmt3(std::isfinite(half) ? half : 0.0));
}

std::string multiplierText(double level) { return fmt::format("×{:g}", level); }

std::string joined(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

}  // namespace

LinePlot robustnessLinePlot(const RobustnessTable& table, const std::string& model,
                            const std::string& metric, std::string* note) {
  const MetricInfo mi = metricInfo(metric);
  LinePlot p;
  p.title = fmt::format("{} vs {} noise", mi.title, model);
  p.y_label = mi.axis;
  p.x_label = table.has_info ? model + " noise: multiplier of the profile, and its magnitudes"
                             : model + " noise multiplier";
  p.x_prefix = "×";
  p.y_fixed_max = mi.rate ? 1.0 : 0.0;
  p.band_label = "95 % interval";
  if (const RobustnessSweepInfo* sw = sweepOf(table, model)) {
    for (const NoiseScale& s : sw->scales) p.x_rows.push_back({s.caption, s.per_level, s.unit});
  }
  std::vector<std::string> left_out;
  int k = 0;
  for (const std::string& curve : curvesOf(table)) {
    const std::string colour = kColours[k++ % 6];
    if (metric == "collisions" && isKinematic(curve)) {
      left_out.push_back(curve);
      continue;
    }
    const auto rows = curveRows(table, curve, model);
    auto series = [&](const std::string& m, const std::string& name, bool dashed) {
      PlotSeries s;
      s.name = name;
      s.colour = colour;
      s.dashed = dashed;
      for (const RobustnessRow* r : rows) {
        const MetricEstimate& e = r->metrics.at(m);
        s.x.push_back(r->level);
        s.y.push_back(e.mean);
        s.lo.push_back(e.lo);
        s.hi.push_back(e.hi);
      }
      p.series.push_back(std::move(s));
    };
    if (mi.has_discrete) {
      series(metric, curve + " continuous", false);
      series("discrete_" + metric, curve + " discrete", true);
    } else {
      series(metric, curve, false);
    }
  }
  if (note != nullptr) {
    *note = left_out.empty()
                ? std::string()
                : "Not plotted: " + joined(left_out, ", ") +
                      " (a kinematic body counts no contacts: it stops where it meets the scene, "
                      "outcome blocked, so its collisions are 0 by construction).";
  }
  return p;
}

std::vector<RobustnessPlot> writeRobustnessPlots(const RobustnessTable& table,
                                                 const std::string& dir,
                                                 const std::string& prefix) {
  fs::create_directories(dir);
  std::vector<RobustnessPlot> out;
  for (const std::string& model : modelsOf(table)) {
    for (const std::string& metric : robustnessPlotMetrics()) {
      RobustnessPlot plot{model, metric, "", ""};
      const LinePlot p = robustnessLinePlot(table, model, metric, &plot.note);
      if (!p.series.empty()) {
        plot.file = prefix + model + "_" + metric + ".svg";
        writeTextFile((fs::path(dir) / plot.file).string(), svgLinePlot(p));
      }
      out.push_back(std::move(plot));
    }
  }
  return out;
}

std::string robustnessReportHtml(const std::string& run_dir, const std::string& images_dir,
                                 const std::string& images_rel, const std::string& report_to_run) {
  std::string h = "<h2>Robustness</h2>\n";
  if (!fs::exists(fs::path(run_dir) / "robustness.json")) {
    return h +
           "<p>This folder has no robustness.json (the table and settings of `navbridge "
           "robustness`): nothing to show.</p>\n";
  }
  const RobustnessTable t = readRobustnessTable(run_dir);
  const std::vector<std::string> curves = curvesOf(t);
  const std::vector<std::string> models = modelsOf(t);
  auto levelText = [&](const std::string& model, double level) {
    const RobustnessSweepInfo* sw = sweepOf(t, model);
    return sw ? noiseLevelText(sw->scales, level) : std::string(level == 0.0 ? "no noise" : "");
  };

  // What noise breaks it: per curve and model, the first level whose success interval lies
  // wholly below the noise-free run's.
  h += "<h3>What noise breaks it</h3>\n<ul>\n";
  for (const std::string& curve : curves) {
    for (const std::string& model : models) {
      const auto rows = curveRows(t, curve, model);
      if (rows.empty() || rows.front()->model != "none") continue;
      const MetricEstimate& base = rows.front()->metrics.at("success");
      const RobustnessRow* broke = nullptr;
      const RobustnessRow* last = rows.back();
      for (const RobustnessRow* r : rows) {
        if (r->model != "none" && r->metrics.at("success").hi < base.lo) {
          broke = r;
          break;
        }
      }
      std::string line = "<li><b>" + htmlEscape(curve) + "</b>, " + htmlEscape(model) + ": ";
      if (broke != nullptr) {
        line += fmt::format(
            "success falls below the noise-free interval at {} ({}): {} vs {} without noise.",
            multiplierText(broke->level), htmlEscape(levelText(model, broke->level)),
            fmt3(broke->metrics.at("success").mean), fmt3(base.mean));
      } else if (last->model != "none") {
        line += fmt::format(
            "success stays within the noise-free interval up to {} ({}): {} vs {} without "
            "noise.",
            multiplierText(last->level), htmlEscape(levelText(model, last->level)),
            fmt3(last->metrics.at("success").mean), fmt3(base.mean));
      } else {
        line += "no noisy level.";
      }
      h += line + "</li>\n";
    }
  }
  h += "</ul>\n";

  // Settings.
  h += "<h3>Settings</h3>\n<table>\n";
  auto setting = [&](const std::string& name, const std::string& value_html) {
    h += "<tr><th class=\"l\">" + htmlEscape(name) + "</th><td class=\"l\">" + value_html +
         "</td></tr>\n";
  };
  if (t.has_info) {
    const RobustnessInfo& i = t.info;
    std::vector<std::string> esc;
    setting("agent", htmlEscape(i.agent));
    if (!i.connectivity.empty()) {
      setting("connectivity", htmlEscape(i.connectivity));
    } else {
      for (const auto& w : i.worlds) esc.push_back(htmlEscape(w));
      setting("worlds", joined(esc, "<br>"));
    }
    if (!i.episode_sets.empty()) {
      esc.clear();
      for (const auto& e : i.episode_sets) esc.push_back(htmlEscape(e));
      setting("episode sets", joined(esc, ", "));
    }
    if (!i.episode_files.empty()) {
      esc.clear();
      for (const auto& e : i.episode_files) esc.push_back(htmlEscape(e));
      setting("episode files", joined(esc, "<br>"));
    }
    std::string episodes;
    for (const auto& r : t.rows) {
      if (r.model == "none") {
        episodes = std::to_string(r.episodes);
        break;
      }
    }
    if (i.max_episodes >= 0) episodes += fmt::format(" (--max-episodes {})", i.max_episodes);
    setting("episodes per level", episodes);
    setting("max actions per episode", std::to_string(i.max_actions));
    esc.clear();
    for (const auto& m : i.modes) esc.push_back(htmlEscape(m));
    setting("modes", joined(esc, ", "));
    esc.clear();
    for (const auto& r : i.robots) esc.push_back(htmlEscape(r));
    setting("robots", joined(esc, "<br>"));
    setting("seeds", fmt::format("1..{} per level (the mean is over episodes of each episode's "
                                 "mean over seeds)",
                                 i.seeds));
    setting("noise profile",
            i.noise_profile.empty()
                ? std::string("built-in LoCoBot profile (the values of configs/noise/locobot.yaml)")
                : htmlEscape(i.noise_profile));
    esc.clear();
    for (const auto& sw : i.sweeps) {
      std::vector<std::string> levels;
      for (double l : sw.levels) levels.push_back(multiplierText(l));
      esc.push_back(htmlEscape(sw.model + " " + joined(levels, ", ")));
    }
    setting("sweeps (one model on at a time)", joined(esc, "; "));
  } else {
    setting("settings", "not recorded (robustness.json from an older navbridge)");
  }
  setting("interval",
          "95 % percentile bootstrap over episodes (all seeds of an episode together), 1000 "
          "resamples; the tables show mean ± half its width, the exact interval on hover and in "
          "robustness.csv");
  if (t.has_info && !t.info.command.empty())
    setting("command", "<code>" + htmlEscape(t.info.command) + "</code>");
  h += "</table>\n";

  // Noise levels and their physical magnitudes.
  if (t.has_info && !t.info.sweeps.empty()) {
    h += "<h3>Noise levels</h3>\n<table><tr><th class=\"l\">model</th><th>multiplier</th>"
         "<th class=\"l\">magnitude</th></tr>\n";
    for (const auto& sw : t.info.sweeps) {
      for (double l : sw.levels) {
        if (l == 0.0) continue;
        h += "<tr><td class=\"l\">" + htmlEscape(sw.model) + "</td><td>" + multiplierText(l) +
             "</td><td class=\"l\">" + htmlEscape(noiseLevelText(sw.scales, l)) + "</td></tr>\n";
      }
    }
    h += "</table>\n<p class=\"muted\">Magnitudes at multiplier 1 are the profile's "
         "(docs/robustness.md): actuation σ per 0.25 m forward step (n steps add up as σ·√n; "
         "turns have their own yaw error), slip σ of the achieved velocity, drift a yaw bias "
         "per metre, localisation σ of the believed pose per axis, start the radius around the "
         "start node and σ of the start heading.</p>\n";
  }

  // One table per curve.
  const std::vector<std::pair<std::string, std::string>> columns = {
      {"success", "SR"},
      {"spl", "SPL"},
      {"ndtw", "nDTW"},
      {"discrete_success", "SR disc."},
      {"discrete_spl", "SPL disc."},
      {"discrete_ndtw", "nDTW disc."},
      {"navigation_error", "NE (m)"},
      {"collisions", "collisions"}};
  for (const std::string& curve : curves) {
    h += "<h3>" + htmlEscape(curve) +
         "</h3>\n<table><tr><th class=\"l\">model</th>"
         "<th>level</th><th class=\"l\">noise</th>";
    for (const auto& [m, head] : columns) h += "<th>" + htmlEscape(head) + "</th>";
    h += "<th>episodes</th><th class=\"l\">runs (seeds)</th></tr>\n";
    for (const auto& r : t.rows) {
      if (r.curve != curve) continue;
      h += std::string(r.model == "none" ? "<tr class=\"base\">" : "<tr>") + "<td class=\"l\">" +
           htmlEscape(r.model == "none" ? "none (baseline)" : r.model) + "</td><td>" +
           multiplierText(r.level) + "</td><td class=\"l\">" +
           htmlEscape(levelText(r.model, r.level)) + "</td>";
      for (const auto& [m, head] : columns) h += estimateCell(r.metrics.at(m));
      h += "<td>" + std::to_string(r.episodes) + "</td><td class=\"l\">";
      for (std::size_t k = 0; k < r.runs.size(); ++k) {
        const fs::path run = fs::path(r.runs[k]);
        const bool has_report = fs::exists(fs::path(run_dir) / run / "report" / "index.html");
        const std::string href = (fs::path(report_to_run) / run).generic_string() +
                                 (has_report ? "/report/index.html" : "/");
        const std::string label = run.filename().string();
        h += fmt::format("{}<a href=\"{}\" title=\"{}\">{}</a>", k ? " " : "", htmlEscape(href),
                         htmlEscape(has_report ? "eval report of " + r.runs[k] : r.runs[k]),
                         htmlEscape(has_report ? label + " (report)" : label));
      }
      h += "</td></tr>\n";
    }
    h += "</table>\n";
    if (isKinematic(curve)) {
      h += "<p class=\"muted\">Kinematic mode counts no contacts (the body stops where it meets "
           "the scene: outcome blocked), so its collisions are 0 by construction.</p>\n";
    }
  }
  h += "<p class=\"muted\">SR, SPL, nDTW: continuous (the body's path) unless marked discrete "
       "(the localised node path); NE: the continuous navigation error. The runs column links "
       "each seed's eval run folder; <code>navbridge report</code> on one writes its eval "
       "report, which is linked here instead once it exists.</p>\n";

  // Plots, per model, in the order success, SPL, nDTW, collisions, navigation error.
  h += "<h3>Plots</h3>\n<p class=\"muted\">One colour per mode and robot; continuous solid, "
       "discrete dashed (hollow points); shaded: the 95 % interval. Level ×0 is the noise-free "
       "run.</p>\n";
  for (const RobustnessPlot& p : writeRobustnessPlots(t, images_dir, "robustness_")) {
    if (p.metric == robustnessPlotMetrics().front())
      h += "<h4>" + htmlEscape(p.model) + " noise</h4>\n";
    if (!p.file.empty()) {
      h += "<figure><img src=\"" + htmlEscape(images_rel + "/" + p.file) + "\" alt=\"" +
           htmlEscape(metricInfo(p.metric).title + std::string(" vs ") + p.model + " noise") +
           "\">";
      if (!p.note.empty()) h += "<figcaption>" + htmlEscape(p.note) + "</figcaption>";
      h += "</figure>\n";
    } else if (!p.note.empty()) {
      h += "<p class=\"muted\">" + htmlEscape(metricInfo(p.metric).title) + ": " +
           htmlEscape(p.note) + "</p>\n";
    }
  }
  return h;
}

}  // namespace navbridge::bridge
