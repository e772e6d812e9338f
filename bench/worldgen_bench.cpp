// Benchmarks of the procedural world generator (bridge/worldgen) and of loading a bundled world.
//
//   build/bin/bench_worldgen [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
//
// Budgets (issue 3): worldgen of a 10-room two-storey house with 300 episodes <= 10 s (here the
// whole pipeline: plan, furnish, graph, 300 R2R-style paths with 3 instructions each and 300
// RxR-style paths, and encoding every file of the world folder, GLB included, in memory);
// loading a bundled world <= 0.2 s.

#include <benchmark/benchmark.h>

#include <filesystem>

#include "bridge/authoring/worldgen/worldgen.h"
#include "bridge/world/world.h"

namespace {

using namespace navbridge::bridge;

// The source tree, from this file's location (bench/ is one level below the root).
const std::string kWorlds =
    (std::filesystem::path(__FILE__).parent_path().parent_path() / "worlds").string();

void BM_WorldgenTenRoomsTwoStoreys(benchmark::State& state) {
  std::uint64_t seed = 1;
  for (auto _ : state) {
    worldgen::WorldgenOptions o;
    o.seed = seed++;
    o.floors = 2;
    o.min_rooms = 10;
    o.max_rooms = 10;
    o.r2r_paths = static_cast<int>(state.range(0));
    o.rxr_paths = static_cast<int>(state.range(0));
    const worldgen::GeneratedWorld w = worldgen::generateWorld(o);
    const auto files = worldgen::worldFiles(w);
    benchmark::DoNotOptimize(files.size());
  }
}
BENCHMARK(BM_WorldgenTenRoomsTwoStoreys)->Arg(300)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LoadBundledWorld(benchmark::State& state) {
  const std::string dir = kWorlds + "/house0002";
  if (!std::filesystem::exists(dir + "/world.yaml")) {
    state.SkipWithError("worlds/house0002 is absent");
    return;
  }
  for (auto _ : state) {
    const World w = loadWorld(dir);
    benchmark::DoNotOptimize(w.scene->triangleCount());
  }
}
BENCHMARK(BM_LoadBundledWorld)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
