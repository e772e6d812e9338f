// Test helper for tests/python: replays an action trace through the C++ bridge::GraphSim and
// prints every state, so that the Python MatterSim module's states can be compared with C++
// without going through the bindings.
//
//   graph_sim_replay CONNECTIVITY_OR_WORLD TRACE.json > states.jsonl
//
// TRACE.json: {"config": {"batch_size", "discretized", "restricted", "width", "height", "vfov",
// "seed"}, "episode": {"scans", "viewpoints", "headings", "elevations"} (or "random_scans" for
// newRandomEpisode), "actions": [[indices, headingDeltas, elevationDeltas], ...]}. Output: one
// line per state snapshot (after the episode start and after each action), a JSON array over
// the batch of [scanId, step, viewpointId, heading, elevation, viewIndex, [[id, rel_heading,
// rel_elevation, rel_distance], ...]] with numbers printed with 17 significant digits.

#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <filesystem>

#include "bridge/graph/graph_sim.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace nb = navbridge;
namespace fs = std::filesystem;

static void print(const nb::bridge::GraphSim& sim) {
  std::string out = "[";
  bool first = true;
  for (const auto& s : sim.getState()) {
    out += first ? "" : ",";
    first = false;
    out += fmt::format("[\"{}\",{},\"{}\",{:.17g},{:.17g},{},[", s.scanId, s.step,
                       s.location.viewpointId(), s.heading, s.elevation, s.viewIndex);
    for (std::size_t k = 0; k < s.navigableLocations.size(); ++k) {
      const auto& v = s.navigableLocations[k];
      out += fmt::format("{}[\"{}\",{:.17g},{:.17g},{:.17g}]", k ? "," : "", v.viewpointId(),
                         v.rel_heading, v.rel_elevation, v.rel_distance);
    }
    out += "]]";
  }
  std::printf("%s]\n", out.c_str());
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: graph_sim_replay CONNECTIVITY_OR_WORLDS TRACE.json\n");
    return 2;
  }
  try {
    nb::bridge::NavGraphSet graphs;
    const std::string src = argv[1];
    std::vector<std::string> worlds;
    if (fs::exists(fs::path(src) / "world.yaml")) {
      worlds.push_back(src);
    } else if (!fs::exists(fs::path(src) / "scans.txt")) {
      for (const auto& e : fs::directory_iterator(src))
        if (fs::exists(e.path() / "world.yaml")) worlds.push_back(e.path().string());
    }
    if (worlds.empty()) {
      graphs = nb::bridge::NavGraphSet::load(src);
    } else {
      for (const auto& w : worlds) {
        nb::bridge::WorldLoadOptions wo;
        wo.load_mesh = false;
        nb::bridge::addWorldGraph(graphs, nb::bridge::loadWorld(w, wo));
      }
    }
    const nb::Json t = nb::Json::parse(nb::readFileText(argv[2]));
    const nb::Json& c = t.at("config");
    nb::bridge::GraphSimConfig cfg;
    cfg.batch_size = c.at("batch_size").get<int>();
    cfg.discretized_views = c.at("discretized").get<bool>();
    cfg.restricted_navigation = c.at("restricted").get<bool>();
    cfg.camera_width_px = c.at("width").get<int>();
    cfg.camera_height_px = c.at("height").get<int>();
    cfg.vfov_rad = c.at("vfov").get<double>();
    cfg.seed = c.at("seed").get<int>();
    nb::bridge::GraphSim sim(graphs, cfg);
    for (const auto& ep : t.at("episodes")) {
      if (ep.contains("random_scans")) {
        sim.newRandomEpisode(ep.at("random_scans").get<std::vector<std::string>>());
      } else {
        sim.newEpisode(ep.at("scans").get<std::vector<std::string>>(),
                       ep.at("viewpoints").get<std::vector<std::string>>(),
                       ep.at("headings").get<std::vector<double>>(),
                       ep.at("elevations").get<std::vector<double>>());
      }
      print(sim);
      for (const auto& a : ep.at("actions")) {
        sim.makeAction(a.at(0).get<std::vector<int>>(), a.at(1).get<std::vector<double>>(),
                       a.at(2).get<std::vector<double>>());
        print(sim);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graph_sim_replay: %s\n", e.what());
    return 2;
  }
  return 0;
}
