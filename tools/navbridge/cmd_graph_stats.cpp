#include <fmt/format.h>

#include <cstdio>

#include "bridge/graph/graph_stats.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {
namespace {

void printRow(const bridge::GraphStats& s) {
  std::printf("%s\n", fmt::format("{:<14} {:>6} {:>8} {:>7} {:>9.3f} {:>10.3f} {:>7.3f} {:>8.3f} "
                                  "{:>10.1f}",
                                  s.name, s.viewpoints, s.included, s.edges, s.edge_mean_m,
                                  s.edge_median_m, s.edge_p95_m, s.degree_mean, s.degree_median)
                          .c_str());
}

}  // namespace

Command addGraphStats(CLI::App& app) {
  struct Options {
    std::string dir;
    std::vector<std::string> worlds;
    bool total_only = false;
  };
  auto opt = std::make_shared<Options>();
  app.add_option("--connectivity", opt->dir,
                 "Folder with scans.txt and <scan>_connectivity.json files");
  app.add_option("--world", opt->worlds, "World folder(s) instead (docs/worlds.md)");
  app.add_flag("--total-only", opt->total_only, "Print only the line for all scans together");
  app.footer(
      "Edges are undirected edges between included viewpoints (unobstructed both ways); lengths\n"
      "are 3-D distances between camera centres, in metres; degrees count included nodes.");
  return [opt] {
    if (opt->dir.empty() == opt->worlds.empty()) {
      throw InputError("--connectivity/--world", "",
                       "give either --connectivity DIR or --world DIR...");
    }
    const auto set = opt->worlds.empty() ? bridge::NavGraphSet::load(opt->dir)
                                         : bridge::loadWorldGraphs(opt->worlds);
    std::printf("%-14s %6s %8s %7s %9s %10s %7s %8s %10s\n", "scan", "nodes", "included", "edges",
                "edge_mean", "edge_median", "edge_p95", "deg_mean", "deg_median");
    if (!opt->total_only) {
      for (const auto& id : set.scanIds()) printRow(bridge::computeGraphStats(set.scan(id)));
    }
    printRow(bridge::computeGraphStats(set));
    return 0;
  };
}

}  // namespace navbridge::tools
