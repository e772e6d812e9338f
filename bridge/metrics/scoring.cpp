#include "bridge/metrics/scoring.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {
namespace {

// Visits every metric of `m` as (name, value).
template <typename F>
void forEachMetric(const EpisodeMetrics& m, F&& f) {
  f("trajectory_length", m.trajectory_length);
  f("navigation_error", m.navigation_error);
  f("oracle_error", m.oracle_error);
  f("success", m.success);
  f("oracle_success", m.oracle_success);
  f("spl", m.spl);
  f("spl_ref_length", m.spl_ref_length);
  f("ndtw", m.ndtw);
  f("sdtw", m.sdtw);
  f("cls", m.cls);
  f("steps", static_cast<double>(m.steps));
}

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json summaryObject(const MetricSummary& s) {
  Json o = Json::object();
  o["episodes"] = s.episodes;
  o["missing"] = s.missing;
  o["unreachable"] = s.unreachable;
  Json means = Json::object();
  for (std::size_t k = 0; k < s.means.size(); ++k) means[metricNames()[k]] = number(s.means[k]);
  o["mean"] = std::move(means);
  return o;
}

std::vector<int> indicesOf(const NavGraph& g, const std::vector<std::string>& ids,
                           const std::string& source, const std::string& field, bool trajectory) {
  std::vector<int> out;
  out.reserve(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto ix = g.find(ids[i]);
    const std::string at = fmt::format("{}{}[{}]{}", field, trajectory ? ".trajectory" : ".path", i,
                                       trajectory ? "[0]" : "");
    if (!ix) throw InputError(source, at, "unknown viewpoint " + ids[i] + " in scan " + g.scanId());
    if (!g.included(*ix)) {
      throw InputError(
          source, at,
          "viewpoint " + ids[i] + " is excluded from the connectivity graph of " + g.scanId());
    }
    out.push_back(*ix);
  }
  return out;
}

}  // namespace

const std::vector<std::string>& metricNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    forEachMetric(EpisodeMetrics{}, [&](const char* name, double) { n.emplace_back(name); });
    return n;
  }();
  return names;
}

MetricSummary summarize(const std::vector<const ScoredEpisode*>& episodes) {
  MetricSummary s;
  s.episodes = static_cast<int>(episodes.size());
  const std::size_t n_metrics = metricNames().size();
  std::vector<double> sums(n_metrics, 0.0);
  std::vector<int> finite(n_metrics, 0);
  for (const ScoredEpisode* e : episodes) {
    s.missing += e->missing;
    s.unreachable += !std::isfinite(e->metrics.navigation_error);
    std::size_t k = 0;
    forEachMetric(e->metrics, [&](const char*, double v) {
      if (std::isfinite(v)) {
        sums[k] += v;
        ++finite[k];
      }
      ++k;
    });
  }
  s.means.resize(n_metrics);
  for (std::size_t k = 0; k < n_metrics; ++k) {
    s.means[k] = finite[k] ? sums[k] / finite[k] : std::numeric_limits<double>::quiet_NaN();
  }
  return s;
}

double MetricSummary::mean(const std::string& metric) const {
  const auto& names = metricNames();
  for (std::size_t k = 0; k < names.size() && k < means.size(); ++k) {
    if (names[k] == metric) return means[k];
  }
  throw std::out_of_range("unknown metric " + metric);
}

ScoreResult scoreSubmission(const NavGraphSet& graphs, const std::vector<Episode>& episodes,
                            const std::vector<Prediction>& predictions,
                            const std::string& predictions_source, const ScoreOptions& options) {
  std::unordered_map<std::string, const Prediction*> by_id;
  by_id.reserve(predictions.size());
  for (const auto& p : predictions) by_id.emplace(p.instr_id, &p);

  std::vector<std::string> missing;
  for (const auto& e : episodes) {
    if (!by_id.count(e.instr_id)) missing.push_back(e.instr_id);
  }
  if (!missing.empty() && !options.allow_missing) {
    std::string list;
    for (std::size_t i = 0; i < missing.size() && i < 5; ++i) list += (i ? ", " : "") + missing[i];
    if (missing.size() > 5) list += ", ...";
    throw InputError(predictions_source, "",
                     fmt::format("no trajectory for {} of {} episodes (first: {}); use "
                                 "--allow-missing to score them as failures",
                                 missing.size(), episodes.size(), list));
  }

  ScoreResult result;
  result.episodes.reserve(episodes.size());
  std::size_t matched = 0;
  for (const auto& e : episodes) {
    const NavGraph& g = graphs.scan(e.scan);
    const std::vector<int> ref = indicesOf(g, e.path, e.source, e.field, false);
    ScoredEpisode out;
    out.instr_id = e.instr_id;
    out.group = e.split.empty() ? e.source : e.split;
    auto it = by_id.find(e.instr_id);
    if (it == by_id.end()) {
      out.missing = true;
      const double l_star = g.distance(ref.front(), ref.back());
      out.metrics.navigation_error = l_star;
      out.metrics.oracle_error = l_star;
    } else {
      ++matched;
      const Prediction& p = *it->second;
      const std::vector<int> pred =
          indicesOf(g, p.viewpoints, predictions_source, p.field, !p.headings_rad.empty());
      if (pred.front() != ref.front()) {
        throw InputError(predictions_source, p.field + ".trajectory[0]",
                         fmt::format("trajectory of {} starts at {}, but the episode starts at {}",
                                     e.instr_id, p.viewpoints.front(), e.path.front()));
      }
      for (std::size_t k = 1; k < pred.size(); ++k) {
        if (pred[k] != pred[k - 1] && !g.adjacent(pred[k - 1], pred[k]))
          ++result.non_adjacent_moves;
      }
      out.metrics = scoreEpisode(g, ref, pred, options.metrics);
    }
    result.episodes.push_back(std::move(out));
  }
  result.ignored_predictions = static_cast<int>(predictions.size() - matched);

  std::vector<const ScoredEpisode*> all;
  std::map<std::string, std::vector<const ScoredEpisode*>> groups;
  for (const auto& e : result.episodes) {
    all.push_back(&e);
    groups[e.group].push_back(&e);
  }
  result.overall = summarize(all);
  for (const auto& [name, list] : groups) result.groups[name] = summarize(list);
  return result;
}

std::string episodeJsonLine(const ScoredEpisode& e) {
  Json o = Json::object();
  o["instr_id"] = e.instr_id;
  forEachMetric(e.metrics, [&](const char* name, double v) { o[name] = number(v); });
  o["steps"] = e.metrics.steps;
  return o.dump();
}

std::string summaryJson(const ScoreResult& result, const ScoreOptions& options) {
  Json o = Json::object();
  o["success_distance_m"] = options.metrics.success_distance_m;
  o["collapse_repeats"] = options.metrics.collapse_repeats;
  o["ignored_predictions"] = result.ignored_predictions;
  o["non_adjacent_moves"] = result.non_adjacent_moves;
  o["overall"] = summaryObject(result.overall);
  Json groups = Json::object();
  for (const auto& [name, s] : result.groups) groups[name] = summaryObject(s);
  o["groups"] = std::move(groups);
  return o.dump(2) + "\n";
}

}  // namespace navbridge::bridge
