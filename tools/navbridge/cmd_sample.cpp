// navbridge sample: sample trajectories with templated instructions on a world folder.

#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "bridge/authoring/worldgen/episode_sampler.h"
#include "bridge/graph/episodes.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/output_file.h"

namespace navbridge::tools {

Command addSample(CLI::App& app) {
  struct Options {
    std::string world;
    int count = 0;
    std::string style;
    std::uint64_t seed = 0;
    std::string out;
    std::int64_t first_id = 0;
    std::string split = "train";
    std::string language = "en-US";
  };
  auto opt = std::make_shared<Options>();
  app.add_option("--world", opt->world, "World folder (world.yaml, connectivity.json, ...)")
      ->required();
  app.add_option("--count", opt->count, "Paths to sample")
      ->required()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--style", opt->style, "r2r or rxr")
      ->required()
      ->check(CLI::IsMember({"r2r", "rxr"}));
  app.add_option("--seed", opt->seed, "Seed of every random draw")->required();
  app.add_option("--out", opt->out, "Episode file to write (R2R JSON or RxR guide JSON)")
      ->required();
  app.add_option("--first-id", opt->first_id, "Path id of the first path; the rest count up")
      ->default_val(0)
      ->check(CLI::Range(0, 1000000000));
  app.add_option("--split", opt->split, "The RxR records' split field")->default_val("train");
  app.add_option("--language", opt->language, "The RxR records' language field")
      ->default_val("en-US");
  app.footer(
      "r2r: shortest paths of 4-7 edges and 5-20 m, 3 instructions each, R2R JSON.\n"
      "rxr: 3 random nodes visited in the shortest order, at most 40 m and 16 steps (as MARVAL\n"
      "samples Gibson), 1 instruction each, RxR guide JSON.\n"
      "Instructions are templated from the world's objects.json (rooms passed, landmarks on\n"
      "either side, turns, stairs, the object nearest the goal); a world without objects gets\n"
      "empty instructions. The same world, options and seed give the same file.");
  return [opt] {
    bridge::WorldLoadOptions load;
    load.load_mesh = false;
    const bridge::World world = bridge::loadWorld(opt->world, load);
    bridge::worldgen::SamplerConfig config;
    config.style = opt->style == "rxr" ? bridge::worldgen::EpisodeStyle::kRxr
                                       : bridge::worldgen::EpisodeStyle::kR2r;
    config.count = opt->count;
    config.first_path_id = opt->first_id;
    std::vector<bridge::worldgen::SampledEpisode> episodes = bridge::worldgen::sampleEpisodes(
        *world.graph, world.rooms, world.objects, config, opt->seed);
    if (episodes.empty()) {
      std::fprintf(stderr, "navbridge: failed: no path in %s satisfies the %s rules\n",
                   opt->world.c_str(), opt->style.c_str());
      return 1;
    }
    for (auto& e : episodes) e.split = opt->split;
    const std::string text =
        config.style == bridge::worldgen::EpisodeStyle::kRxr
            ? bridge::worldgen::rxrJsonText(episodes, *world.graph, opt->language)
            : bridge::worldgen::r2rJsonText(episodes, *world.graph);
    checkReplaceable(opt->out, "--out", "an episode file",
                     [](const std::string& path) { return !bridge::loadEpisodes(path).empty(); });
    std::ofstream out(opt->out, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(opt->out, "", "cannot open the file for writing");
    out << text;
    if (!out) throw InputError(opt->out, "", "cannot write the file");
    if (static_cast<int>(episodes.size()) < opt->count) {
      std::fprintf(stderr,
                   "navbridge: warning: only %zu of %d paths found (the graph has too few "
                   "distinct paths that satisfy the %s rules)\n",
                   episodes.size(), opt->count, opt->style.c_str());
    }
    std::printf("wrote %zu %s episodes of %s to %s%s\n", episodes.size(), opt->style.c_str(),
                world.name().c_str(), opt->out.c_str(),
                world.objects.empty() ? " (no objects: empty instructions)" : "");
    return 0;
  };
}

}  // namespace navbridge::tools
