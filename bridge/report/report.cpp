#include "bridge/report/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <tuple>

#include "bridge/report/map.h"
#include "bridge/report/robustness_report.h"
#include "bridge/run/comparison.h"
#include "bridge/run/run_inputs.h"
#include "bridge/run/validation.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/progress.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

std::string htmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

const char* kStyle = R"(<style>
body { font-family: sans-serif; margin: 1.5em; color: #222; max-width: 1500px; }
h1 { font-size: 1.5em; } h2 { font-size: 1.25em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 0.5em 0 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
tr.bad td { background: #fde8e8; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }
.muted { color: #777; } .episode { margin-bottom: 2em; }
tr.base td { background: #eef4fb; font-weight: 600; }
tr.rate td { background: #f7f7fb; }
h1, code { overflow-wrap: anywhere; }
table.levels td { white-space: nowrap; } table.levels td.l { white-space: normal; }
figure { display: inline-block; margin: 0.3em 1em 1em 0; vertical-align: top; max-width: 100%; }
figcaption { color: #777; font-size: 0.85em; max-width: 46em; }
td.id { font-family: monospace; font-size: 0.9em; overflow-wrap: anywhere; }
:target { outline: 2px solid #e0a000; } tr:target td { background: #fff3c4; }
</style>
)";

std::string fileName(const std::string& text) {
  std::string out;
  for (char c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    out += ok ? c : '_';
  }
  return out;
}

std::string fmtNumber(const Json& v) {
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return fmt::format("{:.4f}", v.get<double>());
  if (v.is_null()) return "-";
  if (v.is_string()) return htmlEscape(v.get<std::string>());
  return htmlEscape(v.dump());
}

// j[group][key], or null when either is missing (records of other versions).
Json field(const Json& j, const char* group, const char* key) {
  if (!j.is_object() || !j.contains(group) || !j[group].is_object() || !j[group].contains(key))
    return Json();
  return j[group][key];
}

// A table of counts with their shares of `total`.
std::string countTable(const std::string& head, const std::map<std::string, int>& counts,
                       int total) {
  std::string h =
      "<table><tr><th class=\"l\">" + htmlEscape(head) + "</th><th>count</th><th>share</th></tr>\n";
  std::vector<std::pair<std::string, int>> rows(counts.begin(), counts.end());
  std::stable_sort(rows.begin(), rows.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  for (const auto& [k, n] : rows) {
    h += fmt::format("<tr><td class=\"l\">{}</td><td>{}</td><td>{:.3f}</td></tr>\n", htmlEscape(k),
                     n, total > 0 ? static_cast<double>(n) / total : 0.0);
  }
  return h + "</table>\n";
}

// The worlds a report can draw on, by scan name; loaded (with their meshes) on first use.
class WorldIndex {
 public:
  explicit WorldIndex(const std::vector<std::string>& dirs) {
    for (const auto& dir : dirs) {
      WorldLoadOptions wo;
      wo.load_mesh = false;
      const World w = loadWorld(dir, wo);
      dirs_.emplace(w.name(), dir);
    }
  }
  const World* find(const std::string& scan) {
    auto it = loaded_.find(scan);
    if (it != loaded_.end()) return it->second.get();
    auto d = dirs_.find(scan);
    if (d == dirs_.end()) return nullptr;
    auto w = std::make_unique<World>(loadWorld(d->second));
    return (loaded_[scan] = std::move(w)).get();
  }
  bool empty() const { return dirs_.empty(); }

 private:
  std::map<std::string, std::string> dirs_;
  std::map<std::string, std::unique_ptr<World>> loaded_;
};

struct Context {
  fs::path run;
  fs::path out;  // run/report
  fs::path images;
  ReportOptions options;
  Json summary;  // summary.json, or null
  std::unique_ptr<WorldIndex> worlds;
  MapOptions map_options;
  std::string html;
};

// Image under report/images/, referenced relatively.
std::string img(const std::string& rel, const std::string& alt) {
  return "<img src=\"" + htmlEscape(rel) + "\" alt=\"" + htmlEscape(alt) + "\">\n";
}

// Why an episode's numbers need reading with care ("" when they do not): an error, or continuous
// SR 0 next to an NE under the success distance because the NE is the straight-line fallback.
std::string episodeFlag(const EpisodeRecord& r) {
  if (r.end == EpisodeEnd::kError) {
    return "errored (scored as a failure): " + r.error.substr(0, r.error.find('\n'));
  }
  if (r.continuous.navigation_error_euclidean && r.continuous.success < 0.5 &&
      r.continuous.navigation_error < 3.0) {
    return "SR 0 with NE < 3 m: no path for the body to the goal (NE is the straight-line "
           "distance)";
  }
  return {};
}

// What an episode failed of, for picking distinct failures: the first failure, or the end.
std::string failureCause(const EpisodeRecord& r) {
  if (r.end == EpisodeEnd::kError) return "error";
  return r.first_failure.empty() ? std::string(episodeEndName(r.end)) : r.first_failure;
}

// a < b with runs of digits compared as numbers: "2_0" < "10_0" ("natural" order).
bool naturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      // Compare the numbers without leading zeros by length, then digit by digit.
      std::size_t ia = i, jb = j;
      while (ia + 1 < ie && a[ia] == '0') ++ia;
      while (jb + 1 < je && b[jb] == '0') ++jb;
      if (ie - ia != je - jb) return ie - ia < je - jb;
      const int cmp = a.compare(ia, ie - ia, b, jb, je - jb);
      if (cmp != 0) return cmp < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// The number at `key` of summary.json (0 when an older summary has none).
int summaryCount(const Json& s, const char* key, const char* sub) {
  if (!s.contains(key) || !s[key].is_object() || !s[key].contains(sub)) return 0;
  return s[key][sub].is_number_integer() ? s[key][sub].get<int>() : 0;
}

// A table of summary.json's groups (`key`: by_scan or by_split), when it has more than one.
void groupTable(std::string& h, const Json& s, const char* key, const char* title,
                const char* head) {
  if (!s.contains(key) || !s[key].is_object() || s[key].size() < 2) return;
  h +=
      fmt::format("<h3>{}</h3>\n<table><tr><th class=\"l\">{}</th><th>episodes</th>", title, head) +
      "<th>errored</th><th>SR disc.</th><th>SR cont.</th><th>SPL disc.</th>"
      "<th>SPL cont.</th><th>nDTW cont.</th></tr>\n";
  const auto value = [](const Json& group, const char* family, const char* m) {
    return group.contains(family) && group[family].contains(m) ? fmtNumber(group[family][m])
                                                               : std::string("-");
  };
  for (const auto& [name, m] : s[key].items()) {
    h += "<tr><td class=\"l\">" + htmlEscape(name) + "</td><td>" +
         fmtNumber(m.value("episodes", Json(0))) + "</td><td>" +
         fmtNumber(m.value("errored", Json(0))) + "</td><td>" + value(m, "discrete", "success") +
         "</td><td>" + value(m, "continuous", "success") + "</td><td>" +
         value(m, "discrete", "spl") + "</td><td>" + value(m, "continuous", "spl") + "</td><td>" +
         value(m, "continuous", "ndtw") + "</td></tr>\n";
  }
  h += "</table>\n";
}

// summary.json's episode_rates, as the tables name them.
constexpr std::pair<const char*, const char*> kEpisodeRates[] = {
    {"fall rate", "fall_rate"}, {"stuck rate", "stuck_rate"}, {"collision rate", "collision_rate"}};

// What the fall, stuck and collision rates of summary.json `s` count, in its own terms: its
// fall and stuck rules, its counts, and the errored episodes in the denominator.
std::string episodeRatesNote(const Json& s) {
  if (!s.contains("episode_rates") || !s["episode_rates"].is_object()) {
    return "Fall, stuck and collision rates: not recorded (this run's summary.json has no "
           "episode_rates: a run of an older navbridge).";
  }
  const Json& r = s["episode_rates"];
  const int episodes = s.value("episodes", 0);
  const auto count = [&](const char* key) {
    return r.contains(key) && r[key].is_number_integer() ? std::to_string(r[key].get<int>())
                                                         : std::string("?");
  };
  std::string t = fmt::format(
      "Fall, stuck and collision rates are shares of all {} episodes ({} fell, {} stuck, {} "
      "collided); the denominator includes the errored episodes ({}), each counted by what its "
      "record holds from before its error. ",
      episodes, count("fell"), count("stuck"), count("collided"),
      summaryCount(s, "errored", "count"));
  const Json drop = field(r, "fall_rule", "drop_m");
  t += drop.is_number() ? fmt::format(
                              "Fell: an action ended with outcome fell, the body more than {:g} m "
                              "(fall_drop_m) below the floor its move began on while not grounded, "
                              "or out of the world (only physics mode falls). ",
                              drop.get<double>())
                        : std::string(
                              "Fell: an action ended with outcome fell (the drop that counts as a "
                              "fall is not recorded in this summary.json; only physics mode "
                              "falls). ");
  const Json window = field(r, "stuck_rule", "window_actions");
  const Json dist = field(r, "stuck_rule", "distance_m");
  const Json angle = field(r, "stuck_rule", "angle_deg");
  if (window.is_number() && dist.is_number() && angle.is_number()) {
    t += fmt::format(
        "Stuck: over some window of {} consecutive actions the body's true pose at its end was "
        "less than {:g} m from and less than {:g}° turned from its pose at its start. ",
        window.get<int>(), dist.get<double>(), angle.get<double>());
  } else {
    t += "Stuck: the rule is not recorded in this summary.json. ";
  }
  return t + "Collided: at least one contact. (docs/eval.md, \"Fall and stuck\".)";
}

void evalSection(Context& c) {
  const Json& s = c.summary;
  std::string& h = c.html;
  h += c.options.compare.empty() ? "<h2>Evaluation</h2>\n<table>"
                                 : "<h2>Evaluation of run A</h2>\n<table>";
  for (const char* k : {"episodes", "mode", "agent", "robot", "seed"}) {
    if (s.contains(k))
      h += fmt::format("<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>", k,
                       fmtNumber(s[k]));
  }
  h += "</table>\n";
  // Summary table: discrete vs continuous.
  std::vector<std::string> metrics = {"success",      "oracle_success",
                                      "spl",          "collisions",
                                      "ndtw",         "sdtw",
                                      "cls",          "navigation_error",
                                      "oracle_error", "trajectory_length",
                                      "steps",        "spl_ref_length"};
  std::set<std::string> seen(metrics.begin(), metrics.end());
  for (const char* g : {"discrete", "continuous"}) {
    if (!s.contains(g)) continue;
    for (const auto& item : s[g].items()) {
      if (seen.insert(item.key()).second) metrics.push_back(item.key());
    }
  }
  h += "<h3>Metrics (means)</h3>\n<table><tr><th class=\"l\">metric</th><th>discrete</th>"
       "<th>continuous</th></tr>\n";
  const int episodes = s.value("episodes", 0);
  // A mean, and over how many episodes when some were left out (summary.json's left_out_of_means).
  const auto mean = [&](const char* family, const std::string& m) {
    std::string v = fmtNumber(s[family][m]);
    const Json& left = s.contains("left_out_of_means") && s["left_out_of_means"].contains(family)
                           ? s["left_out_of_means"][family]
                           : Json();
    if (left.is_object() && left.contains(m) && left[m].is_number_integer())
      v += fmt::format(" ({}/{})", episodes - left[m].get<int>(), episodes);
    return v;
  };
  for (const auto& m : metrics) {
    const bool d = s.contains("discrete") && s["discrete"].contains(m);
    const bool k = s.contains("continuous") && s["continuous"].contains(m);
    if (!d && !k) continue;
    h += "<tr><td class=\"l\">" + htmlEscape(m) + "</td><td>" + (d ? mean("discrete", m) : "-") +
         "</td><td>" + (k ? mean("continuous", m) : "-") + "</td></tr>\n";
    // VLN-PE's rates beside SR and SPL: properties of the body's motion, so continuous only.
    if (m == "spl") {
      for (const auto& [name, key] : kEpisodeRates) {
        const Json v = field(s, "episode_rates", key);
        h += "<tr class=\"rate\"><td class=\"l\">" + std::string(name) + "</td><td>-</td><td>" +
             (v.is_number() ? fmtNumber(v) : std::string("not recorded")) + "</td></tr>\n";
      }
    }
  }
  h += "</table>\n";
  h += "<p class=\"muted\">Rates and scores are means over every episode, an errored or "
       "unreachable one counting 0; distances (NE, OE, TL) over the episodes where they are "
       "finite, (n/N) when some are not (docs/metrics.md).</p>\n";
  h += "<p class=\"muted\">" + htmlEscape(episodeRatesNote(s)) + "</p>\n";
  std::vector<std::string> notes;
  if (const int e = summaryCount(s, "errored", "count"); e > 0)
    notes.push_back(fmt::format("{} of {} episodes errored (scored as failures)", e, episodes));
  const int ud = summaryCount(s, "unreachable", "discrete");
  const int uc = summaryCount(s, "unreachable", "continuous");
  if (ud > 0 || uc > 0)
    notes.push_back(fmt::format("goal unreachable: {} on the graph, {} for the body", ud, uc));
  if (const int k = summaryCount(s, "continuous_ne_euclidean", "count"); k > 0) {
    notes.push_back(fmt::format(
        "the continuous NE is the straight-line distance in {} episodes (no path for the body)",
        k));
  }
  for (const auto& note : notes) h += "<p><strong>" + htmlEscape(note) + ".</strong></p>\n";
  // Per scan and per split (summary.json's by_scan, by_split), when the run has more than one.
  groupTable(h, s, "by_scan", "Per scan", "scan");
  groupTable(h, s, "by_split", "Per split", "split");

  // Per-episode facts.
  const std::string jsonl = (c.run / "episodes.jsonl").string();
  const std::vector<EpisodeRecord> records = readRecordFile(jsonl);
  // A metric as the tables show it: null (written for a non-finite value) as "-".
  const auto metric = [](double v) { return std::isfinite(v) ? Json(v) : Json(); };
  std::map<std::string, int> outcomes;
  std::map<std::string, int> ends;
  std::map<std::string, int> first;
  std::map<std::string, int> causes;
  int actions = 0;
  int disagreements = 0;
  for (const EpisodeRecord& r : records) {
    ++ends[std::string(episodeEndName(r.end))];
    const std::string& ff = r.first_failure;
    ++first[ff.empty() ? "none" : ff];
    for (const ActionRecord& a : r.actions) {
      ++actions;
      ++outcomes[std::string(actionOutcomeName(a.outcome))];
      if (a.off_graph) ++outcomes["off-graph (localised off the graph)"];
    }
    const bool ds = r.discrete.success > 0.5;
    const bool cs = r.continuous.success > 0.5;
    if (ds != cs) {
      ++disagreements;
      ++causes[ff.empty() ? "final-position" : ff];
    }
  }
  const int n = static_cast<int>(records.size());
  h += "<h3>Failure breakdown</h3>\n";
  h += fmt::format(
      "<p>Discrete and continuous success disagree in {} of {} episodes ({:.1f}%).</p>\n",
      disagreements, n, n > 0 ? 100.0 * disagreements / n : 0.0);
  if (!causes.empty()) h += countTable("disagreement cause", causes, disagreements);
  h += countTable("action outcome", outcomes, actions);
  h += countTable("episode end", ends, n);
  h += countTable("first failure", first, n);

  // Worst episodes: failed ones only (continuous or discrete), the worst of each distinct cause
  // first (ordered by continuous success, then disagreement, then continuous NE), then the rest
  // in that order.
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (records[i].continuous.success < 0.5 || records[i].discrete.success < 0.5) {
      order.push_back(i);
    }
  }
  auto key = [&](std::size_t i) {
    const EpisodeRecord& r = records[i];
    const double cs = r.continuous.success;
    const double ds = r.discrete.success;
    const double ne = r.continuous.navigation_error;
    return std::make_tuple(cs, -(std::abs(cs - ds)), -(std::isfinite(ne) ? ne : 0.0));
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  {
    std::vector<std::size_t> first_of_cause;
    std::vector<std::size_t> rest;
    std::set<std::string> seen_causes;
    for (std::size_t i : order) {
      (seen_causes.insert(failureCause(records[i])).second ? first_of_cause : rest).push_back(i);
    }
    order = std::move(first_of_cause);
    order.insert(order.end(), rest.begin(), rest.end());
  }
  // Episodes with the same path and the same outcome (an R2R path's three instructions, for an
  // oracle) are shown once.
  std::vector<std::vector<std::size_t>> shown;
  std::map<std::string, std::size_t> same;
  for (std::size_t i : order) {
    if (static_cast<int>(shown.size()) >= c.options.worst) break;
    const EpisodeRecord& r = records[i];
    const std::string sig = r.scan + "|" + Json(r.reference_path).dump() + "|" +
                            Json(r.discrete_path).dump() + "|" + std::string(episodeEndName(r.end));
    auto it = same.find(sig);
    if (it != same.end()) {
      shown[it->second].push_back(i);
      continue;
    }
    same.emplace(sig, shown.size());
    shown.push_back({i});
  }
  h += fmt::format("<h3>Worst {} episodes</h3>\n", shown.size());
  h += "<p class=\"muted\">Failed episodes only (continuous or discrete): the worst of each "
       "distinct cause (first failure, or error) first, then the others; worst means by "
       "continuous success, then discrete/continuous disagreement, then continuous navigation "
       "error. Episodes with the same reference path, localised path and end are shown "
       "once.</p>\n";
  ProgressBar bar(shown.size(), "maps", c.options.quiet);
  for (std::size_t k = 0; k < shown.size(); ++k) {
    const EpisodeRecord& r = records[shown[k].front()];
    const std::string& id = r.instr_id;
    const std::string& scan = r.scan;
    h += "<div class=\"episode\"><h3>" + htmlEscape(id) + " <span class=\"muted\">(" +
         htmlEscape(scan) + ")</span></h3>\n";
    h += fmt::format(
        "<p>end {}, first failure {}, success discrete {} / continuous {}, navigation error "
        "discrete {} m / continuous {} m, contacts {}</p>\n",
        htmlEscape(std::string(episodeEndName(r.end))),
        htmlEscape(r.first_failure.empty() ? std::string("none") : r.first_failure),
        fmtNumber(metric(r.discrete.success)), fmtNumber(metric(r.continuous.success)),
        fmtNumber(metric(r.discrete.navigation_error)),
        fmtNumber(metric(r.continuous.navigation_error)), fmtNumber(Json(r.contacts)));
    if (const std::string flag = episodeFlag(r); !flag.empty())
      h += "<p><strong>" + htmlEscape(flag) + "</strong></p>\n";
    if (shown[k].size() > 1) {
      std::string others;
      for (std::size_t m = 1; m < shown[k].size(); ++m)
        others += (m > 1 ? ", " : "") + htmlEscape(records[shown[k][m]].instr_id);
      h += "<p class=\"muted\">The same path and outcome: " + others + ".</p>\n";
    }
    const World* w = c.worlds ? c.worlds->find(scan) : nullptr;
    if (w == nullptr) {
      h += "<p class=\"muted\">No map: the world of scan " + htmlEscape(scan) +
           " is not known (summary.json names no world folder for it; give --world).</p>\n";
    } else {
      const std::string png = fmt::format("episode_{:02d}_{}.png", k + 1, fileName(id));
      const MapEpisode e = mapEpisode(r);
      writeEpisodeMap(*w, e, c.map_options, (c.images / png).string());
      h += img("images/" + png, "map of episode " + id);
    }
    h += "</div>\n";
    bar.update(k + 1);
  }
  bar.finish();

  h += fmt::format("<h3>All episodes{}</h3>\n",
                   n > c.options.max_rows ? fmt::format(" (first {})", c.options.max_rows) : "");
  h += "<table><tr><th class=\"l\">instr_id</th><th class=\"l\">scan</th><th class=\"l\">end</th>"
       "<th class=\"l\">first failure</th><th>SR disc.</th><th>SR cont.</th><th>NE disc.</th>"
       "<th>NE cont.</th><th>nDTW cont.</th><th>contacts</th><th class=\"l\">note</th></tr>\n";
  // In natural order of the ids (0_0, 0_1, 2_0, 1000_0), not the file's lexicographic one.
  std::vector<std::size_t> by_id(records.size());
  for (std::size_t i = 0; i < by_id.size(); ++i) by_id[i] = i;
  std::stable_sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) {
    return naturalLess(records[a].instr_id, records[b].instr_id);
  });
  for (int i = 0; i < std::min(n, c.options.max_rows); ++i) {
    const EpisodeRecord& r = records[by_id[static_cast<std::size_t>(i)]];
    const bool bad = r.continuous.success < 0.5;
    h += std::string(bad ? "<tr class=\"bad\">" : "<tr>") + "<td class=\"l\">" +
         htmlEscape(r.instr_id) + "</td><td class=\"l\">" + htmlEscape(r.scan) +
         "</td><td class=\"l\">" + htmlEscape(std::string(episodeEndName(r.end))) +
         "</td><td class=\"l\">" + htmlEscape(r.first_failure) + "</td><td>" +
         fmtNumber(metric(r.discrete.success)) + "</td><td>" +
         fmtNumber(metric(r.continuous.success)) + "</td><td>" +
         fmtNumber(metric(r.discrete.navigation_error)) + "</td><td>" +
         fmtNumber(metric(r.continuous.navigation_error)) + "</td><td>" +
         fmtNumber(metric(r.continuous.ndtw)) + "</td><td>" + fmtNumber(Json(r.contacts)) +
         "</td><td class=\"l\">" + htmlEscape(episodeFlag(r)) + "</td></tr>\n";
  }
  h += "</table>\n";
}

std::optional<EdgeVerdict> verdictFromName(const std::string& name) {
  for (EdgeVerdict v : allEdgeVerdicts()) {
    if (name == edgeVerdictName(v)) return v;
  }
  return std::nullopt;
}

// One line of a validate run's edges.jsonl, as the report shows it.
struct EdgeRow {
  std::string scan, robot, from, to;
  EdgeVerdict verdict = EdgeVerdict::kFree;
  std::string label;  // blocking_label, else "object N", else empty
  Json plan_ratio;    // null without a plan
  Json min_clearance_m;
  std::string anchor;     // id of its row in the non-free edges table
  int first_failing = 0;  // episodes whose first failing edge it is
};

// One line of a validate run's episodes.jsonl.
struct PathRow {
  std::string instr_id, scan, robot, group, split, first_failing_edge, reason;
  bool executable = true;
};

// The verdicts that are not free, the worst first: no way through (blocked, step, no-floor,
// slope, headroom), then a way round (detour).
const std::vector<EdgeVerdict>& nonFreeBySeverity() {
  static const std::vector<EdgeVerdict> kOrder = {EdgeVerdict::kBlocked,  EdgeVerdict::kStep,
                                                  EdgeVerdict::kNoFloor,  EdgeVerdict::kSlope,
                                                  EdgeVerdict::kHeadroom, EdgeVerdict::kDetour};
  return kOrder;
}

std::string verdictSwatch(EdgeVerdict v) {
  const Rgb col = verdictColour(v);
  return fmt::format("<span style=\"color:rgb({},{},{})\">&#9632;</span> {}", col[0], col[1],
                     col[2], edgeVerdictName(v));
}

std::string shareCell(int part, int whole) {
  if (whole == 0) return "<td>-</td>";
  return fmt::format("<td>{}/{} ({:.3f})</td>", part, whole, static_cast<double>(part) / whole);
}

// The verdict share table from summary.json (one column per robot).
void verdictShareTable(Context& c, const Json& robots) {
  std::string& h = c.html;
  h += "<h3>Edge verdicts (share of edges)</h3>\n<table><tr><th class=\"l\">verdict</th>";
  for (const auto& r : robots.items()) h += "<th>" + htmlEscape(r.key()) + "</th>";
  h += "</tr>\n";
  for (EdgeVerdict v : allEdgeVerdicts()) {
    const std::string name = edgeVerdictName(v);
    h += "<tr><td class=\"l\">" + verdictSwatch(v) + "</td>";
    for (const auto& r : robots.items()) {
      const Json e = r.value().is_object() ? r.value().value("edges", Json()) : Json();
      h += "<td>" + fmtNumber(field(e, "shares", name.c_str())) + "</td>";
    }
    h += "</tr>\n";
  }
  h += "<tr><td class=\"l\">executable</td>";
  for (const auto& r : robots.items())
    h += "<td>" + fmtNumber(field(r.value(), "edges", "executable_share")) + "</td>";
  h += "</tr>\n<tr><td class=\"l\">edges</td>";
  for (const auto& r : robots.items())
    h += "<td>" + fmtNumber(field(r.value(), "edges", "total")) + "</td>";
  h += "</tr>\n</table>\n";
}

void validateSection(Context& c) {
  const Json robots_json = c.summary["robots"].is_object() ? c.summary["robots"] : Json::object();
  std::vector<std::string> robots;
  for (const auto& r : robots_json.items()) robots.push_back(r.key());

  // The records, which say everything the tables need (older runs' summaries lack by_scan).
  std::vector<EdgeRow> edges;
  const std::string edges_path = (c.run / "edges.jsonl").string();
  for (const Json& e : parseJsonLines(readFileText(edges_path), edges_path)) {
    const auto v = verdictFromName(e.value("verdict", std::string()));
    if (!v) continue;
    EdgeRow row;
    row.scan = e.value("scan", std::string());
    row.robot = e.value("robot", std::string());
    row.from = e.value("from", std::string());
    row.to = e.value("to", std::string());
    row.verdict = *v;
    const Json label = e.value("blocking_label", Json());
    const Json object = e.value("blocking_object", Json());
    if (label.is_string()) {
      row.label = label.get<std::string>();
    } else if (object.is_number_integer()) {
      row.label = "object " + std::to_string(object.get<long long>());
    }
    row.plan_ratio = e.value("plan_ratio", Json());
    row.min_clearance_m = e.value("min_clearance_m", Json());
    edges.push_back(std::move(row));
  }
  for (const auto& e : edges) {
    if (std::find(robots.begin(), robots.end(), e.robot) == robots.end()) robots.push_back(e.robot);
  }
  std::vector<PathRow> paths;
  const fs::path episodes_path = c.run / "episodes.jsonl";
  if (fs::exists(episodes_path)) {
    for (const Json& e :
         parseJsonLines(readFileText(episodes_path.string()), episodes_path.string())) {
      PathRow p;
      p.instr_id = e.value("instr_id", std::string());
      p.scan = e.value("scan", std::string());
      p.robot = e.value("robot", std::string());
      p.group = e.value("group", std::string());
      // Runs before `split` was recorded: the group (the file's name) gives it.
      p.split = e.contains("split") && e["split"].is_string() ? e["split"].get<std::string>()
                                                              : splitOfFile(p.group);
      p.executable = e.value("executable", true);
      if (e.contains("first_failing_edge") && e["first_failing_edge"].is_string())
        p.first_failing_edge = e["first_failing_edge"].get<std::string>();
      if (e.contains("reason") && e["reason"].is_string())
        p.reason = e["reason"].get<std::string>();
      paths.push_back(std::move(p));
    }
  }

  // Non-free edges, the worst verdict first, then by robot, scan and ids.
  std::vector<std::size_t> non_free;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (edges[i].verdict != EdgeVerdict::kFree) non_free.push_back(i);
  }
  const auto severity = [](EdgeVerdict v) {
    const auto& order = nonFreeBySeverity();
    return std::find(order.begin(), order.end(), v) - order.begin();
  };
  std::stable_sort(non_free.begin(), non_free.end(), [&](std::size_t a, std::size_t b) {
    const EdgeRow& x = edges[a];
    const EdgeRow& y = edges[b];
    return std::make_tuple(severity(x.verdict), x.robot, x.scan, x.from, x.to) <
           std::make_tuple(severity(y.verdict), y.robot, y.scan, y.from, y.to);
  });
  const std::size_t max_rows = static_cast<std::size_t>(std::max(0, c.options.max_rows));
  const std::size_t shown_edges = std::min(non_free.size(), max_rows);
  // (robot, scan, from, to) -> edge; edges are validated once per pair unless --directed. Rows
  // shown in the table get an anchor that episodes link to.
  std::map<std::array<std::string, 4>, std::size_t> edge_of;
  for (std::size_t k = 0; k < non_free.size(); ++k) {
    EdgeRow& e = edges[non_free[k]];
    if (k < shown_edges) e.anchor = fmt::format("edge-{}", k + 1);
    edge_of.emplace(std::array<std::string, 4>{e.robot, e.scan, e.from, e.to}, non_free[k]);
  }
  const auto failingEdge = [&](const PathRow& p) -> EdgeRow* {
    const auto arrow = p.first_failing_edge.find("->");
    if (arrow == std::string::npos) return nullptr;
    const std::string a = p.first_failing_edge.substr(0, arrow);
    const std::string b = p.first_failing_edge.substr(arrow + 2);
    for (const auto& key : {std::array<std::string, 4>{p.robot, p.scan, a, b},
                            std::array<std::string, 4>{p.robot, p.scan, b, a}}) {
      auto it = edge_of.find(key);
      if (it != edge_of.end()) return &edges[it->second];
    }
    return nullptr;
  };
  std::vector<std::size_t> blocked;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (paths[i].executable) continue;
    blocked.push_back(i);
    if (EdgeRow* e = failingEdge(paths[i])) ++e->first_failing;
  }
  std::stable_sort(blocked.begin(), blocked.end(), [&](std::size_t a, std::size_t b) {
    const PathRow& x = paths[a];
    const PathRow& y = paths[b];
    if (x.robot != y.robot) return x.robot < y.robot;
    if (x.scan != y.scan) return x.scan < y.scan;
    if (x.split != y.split) return x.split < y.split;
    return naturalLess(x.instr_id, y.instr_id);
  });

  std::string& h = c.html;
  h += "<h2>Validation</h2>\n";
  // First screen: what is not free, and which episodes fail where.
  std::map<std::string, std::map<EdgeVerdict, int>> counts;  // robot -> verdict -> edges
  std::map<std::string, int> totals;
  for (const auto& e : edges) {
    ++counts[e.robot][e.verdict];
    ++totals[e.robot];
  }
  std::map<std::string, std::pair<int, int>> path_counts;  // robot -> (not executable, all)
  for (const auto& p : paths) {
    ++path_counts[p.robot].second;
    if (!p.executable) ++path_counts[p.robot].first;
  }
  h += "<h3>Summary</h3>\n<table><tr><th class=\"l\">robot</th><th>edges</th>";
  std::set<EdgeVerdict> shown_verdicts;  // those with a row in the non-free edges table
  for (std::size_t k = 0; k < shown_edges; ++k) shown_verdicts.insert(edges[non_free[k]].verdict);
  for (EdgeVerdict v : nonFreeBySeverity()) {
    h += shown_verdicts.count(v)
             ? fmt::format("<th><a href=\"#verdict-{0}\">{0}</a></th>", edgeVerdictName(v))
             : fmt::format("<th>{}</th>", edgeVerdictName(v));
  }
  h += "<th>episodes not executable</th></tr>\n";
  for (const auto& robot : robots) {
    h += "<tr><td class=\"l\">" + htmlEscape(robot) + "</td><td>" + std::to_string(totals[robot]) +
         "</td>";
    for (EdgeVerdict v : nonFreeBySeverity()) {
      const int n = counts[robot][v];
      h += n > 0 ? fmt::format("<td><strong>{}</strong></td>", n) : std::string("<td>0</td>");
    }
    const auto [bad, all] = path_counts[robot];
    h += all > 0 ? shareCell(bad, all) : std::string("<td>-</td>");
    h += "</tr>\n";
  }
  h += "</table>\n";
  // The first screen names the edges that fail the most episodes: one episode for each
  // distinct first failing edge (an R2R path's three instructions fail on the same one), those
  // that fail the most first.
  constexpr std::size_t kFirstBlocked = 5;
  if (paths.empty()) {
    h += "<p class=\"muted\">No episodes were checked (validate --episodes).</p>\n";
  } else if (blocked.empty()) {
    h += "<p>Every episode checked is executable for every robot.</p>\n";
  } else {
    // Grouped by the edge, either way, and its verdict, for every robot: (scan, a, b, reason)
    // with a < b.
    struct FailingEdge {
      std::size_t first;  // its first episode, in `blocked` order
      std::set<std::string> robots;
      int episodes = 0;
    };
    std::vector<FailingEdge> distinct;
    std::map<std::string, std::size_t> group_of;
    for (std::size_t i : blocked) {
      const PathRow& p = paths[i];
      std::string a = p.first_failing_edge;
      std::string b;
      if (const auto arrow = a.find("->"); arrow != std::string::npos) {
        b = a.substr(arrow + 2);
        a.resize(arrow);
      }
      const std::string key = p.scan + "|" + std::min(a, b) + "|" + std::max(a, b) + "|" + p.reason;
      auto [it, added] = group_of.emplace(key, distinct.size());
      if (added) distinct.push_back({i, {}, 0});
      distinct[it->second].robots.insert(p.robot);
      ++distinct[it->second].episodes;
    }
    std::stable_sort(
        distinct.begin(), distinct.end(),
        [](const FailingEdge& x, const FailingEdge& y) { return x.episodes > y.episodes; });
    h += fmt::format(
        "<p><strong>{} episode paths are not executable</strong>, on {} distinct first failing "
        "edges; those that fail the most (all <a href=\"#blocked-episodes\">below</a>):</p>\n"
        "<ul>\n",
        blocked.size(), distinct.size());
    for (std::size_t k = 0; k < std::min(kFirstBlocked, distinct.size()); ++k) {
      const PathRow& p = paths[distinct[k].first];
      const EdgeRow* e = failingEdge(p);
      std::string where = htmlEscape(p.first_failing_edge);
      if (e != nullptr && !e->anchor.empty())
        where = "<a href=\"#" + e->anchor + "\">" + where + "</a>";
      // "blocked by wall"; a structure kind that names the verdict itself is said once.
      std::string why = htmlEscape(p.reason);
      if (e != nullptr && !e->label.empty()) {
        why = e->label.rfind(p.reason, 0) == 0 || (p.reason == "no-floor" && e->label == "no floor")
                  ? htmlEscape(e->label)
                  : why + " by " + htmlEscape(e->label);
      }
      std::string who;
      for (const auto& r : distinct[k].robots) who += (who.empty() ? "" : ", ") + r;
      h += "<li><code>" + htmlEscape(p.instr_id) + "</code> (" + htmlEscape(p.scan) + ", " +
           htmlEscape(p.split) + ", " + htmlEscape(p.robot) + "): <code>" + where + "</code> " +
           why +
           fmt::format(" &mdash; the first failure of {} episode path{} ({})", distinct[k].episodes,
                       distinct[k].episodes == 1 ? "" : "s", htmlEscape(who)) +
           "</li>\n";
    }
    h += "</ul>\n";
  }

  verdictShareTable(c, robots_json);

  // Per scan: non-free edges and non-executable episodes, per robot.
  std::set<std::string> scans;
  for (const auto& e : edges) scans.insert(e.scan);
  for (const auto& p : paths) scans.insert(p.scan);
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> scan_edges;  // not free, all
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> scan_paths;  // executable
  for (const auto& e : edges) {
    auto& n = scan_edges[{e.scan, e.robot}];
    ++n.second;
    if (e.verdict != EdgeVerdict::kFree) ++n.first;
  }
  for (const auto& p : paths) {
    if (p.group == "predictions") continue;  // per scan: the episode files' paths
    auto& n = scan_paths[{p.scan, p.robot}];
    ++n.second;
    if (p.executable) ++n.first;
  }
  h += "<h3>Per scan</h3>\n<table><tr><th class=\"l\" rowspan=\"2\">scan</th>";
  for (const auto& robot : robots) h += "<th colspan=\"2\">" + htmlEscape(robot) + "</th>";
  h += "</tr>\n<tr>";
  for (std::size_t i = 0; i < robots.size(); ++i)
    h += "<th>edges not free</th><th>episodes executable</th>";
  h += "</tr>\n";
  for (const auto& scan : scans) {
    h += "<tr><td class=\"l\">" + htmlEscape(scan) + "</td>";
    for (const auto& robot : robots) {
      const auto e = scan_edges[{scan, robot}];
      const auto p = scan_paths[{scan, robot}];
      h += e.first > 0 ? fmt::format("<td><a href=\"#map-{}\">{}</a>/{}</td>",
                                     htmlEscape(fileName(scan + "_" + robot)), e.first, e.second)
                       : fmt::format("<td>0/{}</td>", e.second);
      h += shareCell(p.first, p.second);
    }
    h += "</tr>\n";
  }
  h += "</table>\n";

  // Per split and scan (a split of several worlds is never one row; its total follows them).
  std::map<std::string, std::map<std::string, std::map<std::string, std::pair<int, int>>>>
      split_paths;  // split -> scan -> robot -> (executable, all)
  for (const auto& p : paths) {
    auto& n = split_paths[p.split][p.scan][p.robot];
    ++n.second;
    if (p.executable) ++n.first;
  }
  if (!split_paths.empty()) {
    h += "<h3>Per split</h3>\n<p class=\"muted\">Episodes executable, by episode set (the file's "
         "name without .json) and scan.</p>\n<table><tr><th class=\"l\">split</th>"
         "<th class=\"l\">scan</th>";
    for (const auto& robot : robots) h += "<th>" + htmlEscape(robot) + "</th>";
    h += "</tr>\n";
    for (const auto& [split, by_scan] : split_paths) {
      std::map<std::string, std::pair<int, int>> total;
      for (const auto& [scan, by_robot] : by_scan) {
        h += "<tr><td class=\"l\">" + htmlEscape(split) + "</td><td class=\"l\">" +
             htmlEscape(scan) + "</td>";
        for (const auto& robot : robots) {
          auto it = by_robot.find(robot);
          const auto n = it == by_robot.end() ? std::make_pair(0, 0) : it->second;
          total[robot].first += n.first;
          total[robot].second += n.second;
          h += shareCell(n.first, n.second);
        }
        h += "</tr>\n";
      }
      if (by_scan.size() > 1) {
        h += "<tr class=\"base\"><td class=\"l\">" + htmlEscape(split) +
             fmt::format("</td><td class=\"l\">all {} scans</td>", by_scan.size());
        for (const auto& robot : robots) h += shareCell(total[robot].first, total[robot].second);
        h += "</tr>\n";
      }
    }
    h += "</table>\n";
  }

  // Every non-free edge, the worst verdict first.
  h += "<h3 id=\"non-free-edges\">Edges that are not free</h3>\n";
  if (non_free.empty()) {
    h += "<p>Every edge is free for every robot.</p>\n";
  } else {
    const std::size_t shown = shown_edges;
    h += "<p class=\"muted\">Sorted by verdict, the worst first:";
    std::map<EdgeVerdict, int> all_counts;
    for (std::size_t i : non_free) ++all_counts[edges[i].verdict];
    for (EdgeVerdict v : nonFreeBySeverity()) {
      if (all_counts[v] == 0) continue;
      h += shown_verdicts.count(v) ? fmt::format(" <a href=\"#verdict-{0}\">{0}</a> ({1})",
                                                 edgeVerdictName(v), all_counts[v])
                                   : fmt::format(" {} ({})", edgeVerdictName(v), all_counts[v]);
    }
    h += ". What blocked: the object's label (objects.json), else the kind of structure (wall, "
         "door frame, step (stairs or a ledge), no floor); plan ratio: the detour's length over "
         "the straight distance; min clearance: the smallest lateral margin along the straight "
         "walk, m (docs/validate.md).";
    if (shown < non_free.size())
      h += fmt::format(" The first {} of {} (--max-rows); all are in edges.jsonl.", shown,
                       non_free.size());
    h += "</p>\n<table class=\"edges\"><tr><th class=\"l\">verdict</th><th class=\"l\">scan</th>"
         "<th class=\"l\">robot</th><th class=\"l\">from</th><th class=\"l\">to</th>"
         "<th class=\"l\">what blocked</th><th>plan ratio</th><th>min clearance</th>"
         "<th>first failure of episodes</th></tr>\n";
    std::set<EdgeVerdict> anchored;
    for (std::size_t k = 0; k < shown; ++k) {
      const EdgeRow& e = edges[non_free[k]];
      std::string id = "id=\"" + e.anchor + "\"";
      h += "<tr " + id + "><td class=\"l\">";
      if (anchored.insert(e.verdict).second)
        h += fmt::format("<span id=\"verdict-{}\"></span>", edgeVerdictName(e.verdict));
      h += verdictSwatch(e.verdict) + "</td><td class=\"l\">" + htmlEscape(e.scan) +
           "</td><td class=\"l\">" + htmlEscape(e.robot) + "</td><td class=\"l id\">" +
           htmlEscape(e.from) + "</td><td class=\"l id\">" + htmlEscape(e.to) +
           "</td><td class=\"l\">" + (e.label.empty() ? "-" : htmlEscape(e.label)) + "</td><td>" +
           fmtNumber(e.plan_ratio) + "</td><td>" + fmtNumber(e.min_clearance_m) + "</td><td>" +
           (e.first_failing > 0 ? std::to_string(e.first_failing) : std::string("-")) +
           "</td></tr>\n";
    }
    h += "</table>\n";
  }

  // Maps, only of the (scan, robot) pairs with an edge that is not free.
  std::map<std::pair<std::string, std::string>, std::vector<const EdgeRow*>> by_map;
  for (const auto& e : edges) by_map[{e.scan, e.robot}].push_back(&e);
  std::vector<std::pair<std::string, std::string>> all_free;
  std::vector<std::pair<std::string, std::string>> drawn;
  for (const auto& [k, list] : by_map) {
    const bool any = std::any_of(list.begin(), list.end(),
                                 [](const EdgeRow* e) { return e->verdict != EdgeVerdict::kFree; });
    (any ? drawn : all_free).push_back(k);
  }
  h += "<h3>Graph maps, edges coloured by verdict</h3>\n";
  if (!all_free.empty()) {
    std::string list;
    for (const auto& [scan, robot] : all_free)
      list += (list.empty() ? "" : ", ") + htmlEscape(scan) + " (" + htmlEscape(robot) + ")";
    h += "<p class=\"muted\">All edges free, no map drawn: " + list + ".</p>\n";
  }
  if (!drawn.empty()) {
    ProgressBar bar(drawn.size(), "maps", c.options.quiet);
    std::vector<std::pair<std::string, Rgb>> legend;
    for (EdgeVerdict v : allEdgeVerdicts())
      legend.emplace_back(edgeVerdictName(v), verdictColour(v));
    for (const auto& k : drawn) {
      const auto& [scan, robot] = k;
      const std::string png = fileName(scan + "_" + robot) + ".png";
      const World* w = c.worlds ? c.worlds->find(scan) : nullptr;
      h += "<h3 id=\"map-" + htmlEscape(fileName(scan + "_" + robot)) + "\">" + htmlEscape(scan) +
           ", " + htmlEscape(robot) + "</h3>\n";
      if (w != nullptr) {
        std::vector<MapEdgeColour> colours;
        for (const EdgeRow* e : by_map.at(k)) {
          const auto a = w->graph->find(e->from);
          const auto b = w->graph->find(e->to);
          if (a && b) colours.push_back({*a, *b, verdictColour(e->verdict)});
        }
        MapOptions mo = c.map_options;
        if (c.summary.contains("robot_files") && c.summary["robot_files"].contains(robot) &&
            c.summary["robot_files"][robot].is_string() &&
            fs::exists(c.summary["robot_files"][robot].get<std::string>())) {
          mo = MapOptions::fromBody(
              sim::loadBodySpec(c.summary["robot_files"][robot].get<std::string>()));
          mo.px_per_m = c.map_options.px_per_m;
        }
        mo.title = scan + "  validate: " + robot;
        TopDownMap map(*w, mo);
        map.drawGraph(*w->graph, colours, legend);
        map.writePng((c.images / png).string());
        h += img("images/" + png, "verdicts of " + scan + " for " + robot);
      } else if (fs::exists(c.run / (scan + "_" + robot + ".png"))) {
        fs::copy_file(c.run / (scan + "_" + robot + ".png"), c.images / png,
                      fs::copy_options::overwrite_existing);
        h += img("images/" + png, "verdicts of " + scan + " for " + robot);
      } else {
        h += "<p class=\"muted\">No map for this scan.</p>\n";
      }
      bar.tick();
    }
    bar.finish();
  }

  // Every episode path that is not executable, with where it first fails.
  if (!blocked.empty()) {
    const std::size_t shown = std::min(blocked.size(), max_rows);
    h += "<h3 id=\"blocked-episodes\">Episodes that are not executable</h3>\n";
    if (shown < blocked.size())
      h += fmt::format(
          "<p class=\"muted\">The first {} of {} (--max-rows); all are in "
          "episodes.jsonl.</p>\n",
          shown, blocked.size());
    h += "<table><tr><th class=\"l\">instr_id</th><th class=\"l\">robot</th>"
         "<th class=\"l\">scan</th><th class=\"l\">split</th><th class=\"l\">first failing "
         "edge</th><th class=\"l\">reason</th><th class=\"l\">what blocked</th></tr>\n";
    for (std::size_t k = 0; k < shown; ++k) {
      const PathRow& p = paths[blocked[k]];
      const EdgeRow* e = failingEdge(p);
      std::string where = htmlEscape(p.first_failing_edge);
      if (e != nullptr && !e->anchor.empty())
        where = "<a href=\"#" + e->anchor + "\">" + where + "</a>";
      h += "<tr><td class=\"l\">" + htmlEscape(p.instr_id) + "</td><td class=\"l\">" +
           htmlEscape(p.robot) + "</td><td class=\"l\">" + htmlEscape(p.scan) +
           "</td><td class=\"l\">" + htmlEscape(p.split) + "</td><td class=\"l id\">" + where +
           "</td><td class=\"l\">" + htmlEscape(p.reason) + "</td><td class=\"l\">" +
           (e != nullptr && !e->label.empty() ? htmlEscape(e->label) : std::string("-")) +
           "</td></tr>\n";
    }
    h += "</table>\n";
  }
}

// A difference with its sign; 0 without one.
std::string signedNumber(double v) {
  const std::string t = fmt::format("{:+.4f}", v);
  return t == "+0.0000" || t == "-0.0000" ? "0.0000" : t;
}

// The comparison of the reported run (A) with another (B): one table of the metrics, B − A and
// its interval, and what was compared.
void comparisonSection(Context& c, const RunComparison& cmp) {
  std::string& h = c.html;
  const std::string a = comparedModeName(cmp.a.mode);
  const std::string b = comparedModeName(cmp.b.mode);
  h += "<h2 id=\"comparison\">Comparison: " + htmlEscape(a) + " vs " + htmlEscape(b) + "</h2>\n";
  h += "<table><tr><th class=\"l\">run</th><th class=\"l\">mode</th><th>episodes</th>"
       "<th>errored</th><th class=\"l\">folder</th></tr>\n";
  for (const auto& [name, run] : {std::pair{"A", &cmp.a}, std::pair{"B", &cmp.b}}) {
    h += fmt::format(
        "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td>"
        "<td class=\"l id\">{}</td></tr>\n",
        name, htmlEscape(comparedModeName(run->mode)), run->episodes, run->errored,
        htmlEscape(fs::absolute(run->dir).lexically_normal().string()));
  }
  h += "</table>\n";
  h += "<table class=\"compare\"><tr><th class=\"l\">metric</th><th>A: " + htmlEscape(a) +
       "</th><th>B: " + htmlEscape(b) + "</th><th>B − A</th><th>95 % interval of B − A</th></tr>\n";
  const auto value = [&](double v, int n) {
    if (!std::isfinite(v)) return std::string("not recorded");
    std::string t = fmt::format("{:.4f}", v);
    if (n < cmp.a.episodes) t += fmt::format(" ({}/{})", n, cmp.a.episodes);
    return t;
  };
  for (const ComparisonRow& r : cmp.rows) {
    h += "<tr><td class=\"l\">" + htmlEscape(r.name) + "</td>";
    if (!r.recorded) {
      h += "<td>" + value(r.a, cmp.a.episodes) + "</td><td>" + value(r.b, cmp.b.episodes) +
           "</td><td>-</td><td>-</td></tr>\n";
      continue;
    }
    // An interval that holds 0 is drawn plain, one that does not in bold.
    const bool clear = r.lo > 0.0 || r.hi < 0.0;
    const std::string diff = signedNumber(r.diff);
    h += "<td>" + value(r.a, r.a_episodes) + "</td><td>" + value(r.b, r.b_episodes) + "</td><td>" +
         (clear ? "<strong>" + diff + "</strong>" : diff) + "</td><td>" + "[" + signedNumber(r.lo) +
         ", " + signedNumber(r.hi) + "]</td></tr>\n";
  }
  h += "</table>\n";
  std::string differing;
  for (const auto& d : cmp.differing) differing += (differing.empty() ? "" : ", ") + d;
  h += fmt::format(
      "<p class=\"muted\">Means from each run's summary.json (the continuous family; the "
      "rates from episode_rates): rates and scores over all {} episodes, an errored one counting "
      "as a failure (A {} errored, B {}); "
      "NE and TL over the episodes where finite, (n/N) when some are not. B − A with a 95 % "
      "percentile bootstrap interval over the {} paths (the episodes of one path, an R2R path's "
      "instructions, are resampled together), paired: each of {} draws of paths resamples both "
      "runs (seed {}). Bold: the interval does not hold 0. The runs have the same episodes and "
      "settings{} ({}); written to <code>comparison.json</code> beside this page.</p>\n",
      cmp.a.episodes, cmp.a.errored, cmp.b.errored, cmp.paths, cmp.resamples, cmp.bootstrap_seed,
      differing.empty() ? std::string() : " except " + htmlEscape(differing),
      cmp.settings_from_run_json ? "checked in run.json and summary.json"
                                 : "checked in summary.json only: a run has no run.json");
  h += "<p>The sections below are run A's; run B's own report: <code>navbridge report " +
       htmlEscape(fs::absolute(cmp.b.dir).lexically_normal().string()) + "</code>.</p>\n";
}

void robustnessSection(Context& c) {
  c.html += robustnessReportHtml(c.run.string(), c.images.string(), "images", "..");
}

bool isEval(const fs::path& run, const Json& summary) {
  return fs::exists(run / "episodes.jsonl") && summary.is_object() && summary.contains("mode");
}
bool isValidate(const fs::path& run, const Json& summary) {
  return fs::exists(run / "edges.jsonl") && summary.is_object() && summary.contains("robots");
}
bool isRobustness(const fs::path& run) {
  return fs::exists(run / "robustness.json") || fs::exists(run / "robustness.csv") ||
         fs::is_directory(run / "plots");
}

Json readSummary(const fs::path& run) {
  const fs::path p = run / "summary.json";
  if (!fs::exists(p)) return Json();
  return parseJson(readFileText(p.string()), p.string());
}

}  // namespace

std::string runKind(const std::string& run_dir) {
  const fs::path run(run_dir);
  if (!fs::is_directory(run)) throw InputError(run_dir, "", "not a folder");
  const Json s = readSummary(run);
  std::vector<std::string> kinds;
  if (isEval(run, s)) kinds.push_back("eval");
  if (isValidate(run, s)) kinds.push_back("validate");
  if (isRobustness(run)) kinds.push_back("robustness");
  if (kinds.empty()) {
    throw InputError(run_dir, "",
                     "not a run folder: expected an eval run (summary.json, episodes.jsonl), a "
                     "validate run (summary.json, edges.jsonl) or a robustness run "
                     "(robustness.json, robustness.csv, plots/)");
  }
  std::string out = kinds.front();
  for (std::size_t i = 1; i < kinds.size(); ++i) out += "+" + kinds[i];
  return out;
}

namespace {

// Pictures of an earlier report must not linger, but only what a report writes is removed:
// the .png and .svg files directly in report/images/. Links there are refused, never followed.
void clearReportImages(const fs::path& out, const fs::path& images) {
  auto refuseLink = [](const fs::path& p) {
    std::error_code ec;
    if (fs::is_symlink(fs::symlink_status(p, ec))) {
      throw InputError(p.string(), "",
                       "is a symbolic link: a report writes only its own files (remove the link "
                       "and run report again)");
    }
  };
  refuseLink(out);
  refuseLink(out / "index.html");
  refuseLink(out / "comparison.json");
  refuseLink(images);
  if (fs::is_directory(images)) {
    for (const auto& entry : fs::directory_iterator(images)) refuseLink(entry.path());
    for (const auto& entry : fs::directory_iterator(images)) {
      if (entry.is_regular_file() &&
          (entry.path().extension() == ".png" || entry.path().extension() == ".svg"))
        fs::remove(entry.path());
    }
  }
  fs::create_directories(images);
}

void writeTextFile(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw InputError(path.string(), "", "cannot write the report");
}

}  // namespace

std::string writeReport(const std::string& run_dir, const ReportOptions& options) {
  const std::string kind = runKind(run_dir);
  Context c;
  c.run = fs::path(run_dir);
  c.out = c.run / "report";
  c.images = c.out / "images";
  c.options = options;
  c.summary = readSummary(c.run);
  // Runs that cannot be compared are refused before anything is written.
  std::optional<RunComparison> comparison;
  if (!options.compare.empty()) {
    if (!isEval(c.run, c.summary)) {
      throw InputError(run_dir, "",
                       "--compare needs two eval run folders (summary.json with mode, "
                       "episodes.jsonl); this is a " +
                           kind + " run");
    }
    comparison = compareRuns(run_dir, options.compare);
  }
  clearReportImages(c.out, c.images);
  const fs::path comparison_json = c.out / "comparison.json";
  if (comparison) {
    writeTextFile(comparison_json, comparisonJson(*comparison));
  } else {
    fs::remove(comparison_json);  // an earlier report's comparison does not linger
  }

  std::vector<std::string> world_dirs;
  std::string robot = options.robot;
  if (c.summary.is_object()) {
    if (c.summary.contains("worlds") && c.summary["worlds"].is_array()) {
      for (const auto& w : c.summary["worlds"]) {
        if (w.is_string() && fs::exists(fs::path(w.get<std::string>()) / "world.yaml"))
          world_dirs.push_back(w.get<std::string>());
      }
    }
    if (robot.empty() && c.summary.contains("robot_file") && c.summary["robot_file"].is_string() &&
        fs::exists(c.summary["robot_file"].get<std::string>()))
      robot = c.summary["robot_file"].get<std::string>();
  }
  for (const auto& w : options.worlds) world_dirs.push_back(w);
  // A world named twice (summary and --world) is indexed once, the later one winning.
  c.worlds = std::make_unique<WorldIndex>(world_dirs);
  if (!robot.empty()) c.map_options = MapOptions::fromBody(sim::loadBodySpec(robot));
  c.map_options.px_per_m = 48.0;

  c.html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
      "navbridge report: " +
      htmlEscape(c.run.filename().string()) + "</title>\n" + kStyle + "</head>\n<body>\n";
  c.html += "<h1>navbridge report: " + htmlEscape(fs::absolute(c.run).lexically_normal().string()) +
            "</h1>\n<p class=\"muted\">Run kind: " + htmlEscape(kind) + ".</p>\n";
  if (comparison) comparisonSection(c, *comparison);
  if (isEval(c.run, c.summary)) evalSection(c);
  if (isValidate(c.run, c.summary)) validateSection(c);
  if (isRobustness(c.run)) robustnessSection(c);
  c.html += "</body>\n</html>\n";
  const fs::path index = c.out / "index.html";
  writeTextFile(index, c.html);
  return index.string();
}

}  // namespace navbridge::bridge
