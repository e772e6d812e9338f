#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "bridge/graph/episodes.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/metrics/scoring.h"
#include "sim/core/error.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {
namespace {

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot open for writing");
  out << text;
  out.close();
  if (!out) throw InputError(path, "", "write failed");
}

std::string cell(double v) { return std::isfinite(v) ? fmt::format("{:.4f}", v) : "-"; }

void printTable(const bridge::ScoreResult& r) {
  std::vector<std::pair<std::string, const bridge::MetricSummary*>> cols;
  cols.emplace_back("all", &r.overall);
  if (r.groups.size() > 1) {
    for (const auto& [name, s] : r.groups) cols.emplace_back(name, &s);
  }
  std::string line = fmt::format("{:<20}", "metric");
  for (const auto& [name, s] : cols) line += fmt::format(" {:>16}", name.substr(0, 16));
  std::printf("%s\n", line.c_str());
  line = fmt::format("{:<20}", "episodes");
  for (const auto& [name, s] : cols) line += fmt::format(" {:>16}", s->episodes);
  std::printf("%s\n", line.c_str());
  const auto& names = bridge::metricNames();
  for (std::size_t k = 0; k < names.size(); ++k) {
    line = fmt::format("{:<20}", names[k]);
    for (const auto& [name, s] : cols) line += fmt::format(" {:>16}", cell(s->means[k]));
    std::printf("%s\n", line.c_str());
  }
  if (r.overall.missing)
    std::printf("missing predictions scored as failures: %d\n", r.overall.missing);
  if (r.overall.unreachable) {
    std::printf("episodes ending where the goal is unreachable: %d (left out of TL/NE/OE means)\n",
                r.overall.unreachable);
  }
  if (r.ignored_predictions) {
    std::printf("predictions matching no episode (ignored): %d\n", r.ignored_predictions);
  }
  if (r.non_adjacent_moves) {
    std::printf("moves between non-adjacent viewpoints (scored with their geodesic): %d\n",
                r.non_adjacent_moves);
  }
}

}  // namespace

Command addScore(CLI::App& app) {
  struct Options {
    std::string connectivity;
    std::vector<std::string> episodes;
    std::string predictions;
    std::string per_episode;
    std::string summary;
    bool collapse_repeats = false;
    bool allow_missing = false;
    double success_distance = 3.0;
  };
  auto opt = std::make_shared<Options>();
  app.add_option("--connectivity", opt->connectivity,
                 "Folder with scans.txt and <scan>_connectivity.json (Matterport3D format)")
      ->required();
  app.add_option("--episodes", opt->episodes,
                 "Episode files: R2R JSON, RxR guide JSON or JSON Lines (.gz accepted)")
      ->required();
  app.add_option("--predictions", opt->predictions,
                 "Submission: JSON array of {instr_id, trajectory: [[viewpoint, heading, "
                 "elevation], ...]}")
      ->required();
  app.add_option("--per-episode", opt->per_episode,
                 "Write one JSON object per episode (instr_id and every metric) to this file");
  app.add_option("--summary", opt->summary, "Write the means (overall and per file) as JSON");
  app.add_flag("--collapse-repeats", opt->collapse_repeats,
               "Remove consecutive repeated viewpoints from predictions before scoring (VLN-CE "
               "convention; the default keeps them, as the R2R evaluator and R4R do)");
  app.add_flag("--allow-missing", opt->allow_missing,
               "Score episodes without a trajectory as failures instead of refusing the "
               "submission");
  app.add_option("--success-distance", opt->success_distance,
                 "Success threshold d_th in metres (NE < d_th); also the nDTW/CLS normaliser")
      ->default_val(3.0)
      ->check(finiteIn(0.001, 1000.0));
  app.footer(
      "Metrics (docs/metrics.md): distances are shortest paths on the graph (3-D edge\n"
      "lengths). success = NE < 3 m; spl uses the shortest start-goal distance (official R2R),\n"
      "spl_ref_length the reference path's length (HAMT/DUET); ndtw/sdtw as R4R, cls as Jain et\n"
      "al. 2019. Exit status 2 on bad input, naming the file and field.");
  return [opt] {
    std::vector<bridge::Episode> episodes;
    for (const auto& f : opt->episodes) {
      auto more = bridge::loadEpisodes(f);
      episodes.insert(episodes.end(), std::make_move_iterator(more.begin()),
                      std::make_move_iterator(more.end()));
    }
    const auto predictions = bridge::loadPredictions(opt->predictions);
    const auto graphs = bridge::NavGraphSet::load(opt->connectivity);
    bridge::validateEpisodes(episodes, graphs);
    bridge::ScoreOptions so;
    so.metrics.collapse_repeats = opt->collapse_repeats;
    so.metrics.success_distance_m = opt->success_distance;
    so.allow_missing = opt->allow_missing;
    const std::string pred_source = std::filesystem::path(opt->predictions).filename().string();
    const auto result = bridge::scoreSubmission(graphs, episodes, predictions, pred_source, so);
    if (!opt->per_episode.empty()) {
      std::string text;
      for (const auto& e : result.episodes) text += bridge::episodeJsonLine(e) + "\n";
      writeFile(opt->per_episode, text);
    }
    if (!opt->summary.empty()) writeFile(opt->summary, bridge::summaryJson(result, so));
    printTable(result);
    return 0;
  };
}

}  // namespace navbridge::tools
