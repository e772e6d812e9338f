// Benchmarks of whole evaluation runs (docs/benchmarks.md, docs/scale.md): physics-mode oracle
// runs over every bundled world's episodes with 1 and 2 worker threads (episodes/s), and an
// R2R val-unseen-sized run (2,349 episodes, physics, no rendering) on all cores.
//
//   build/bin/bench_eval --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
// Each iteration is a fresh run (a new plan cache: edge plans are planned again), written to a
// temporary folder. The ratio threads:2 / threads:1 is the parallel speed-up.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"

namespace {

using namespace navbridge;
using namespace navbridge::bridge;
namespace fs = std::filesystem;

const std::string kRoot = NAVBRIDGE_SOURCE_DIR;

std::vector<std::string> worldDirs() {
  std::vector<std::string> dirs;
  for (const char* w : {"house_0001", "house_0002", "house_0003", "house_0004", "house_0005"})
    dirs.push_back(kRoot + "/worlds/" + w);
  return dirs;
}

std::vector<Episode> allEpisodes() {
  std::vector<Episode> out;
  for (const auto& dir : worldDirs()) {
    WorldLoadOptions wo;
    wo.load_mesh = false;
    const World w = loadWorld(dir, wo);
    for (const auto& [name, path] : w.spec.episodes) {
      auto e = loadEpisodes(w.episodesPath(name));
      out.insert(out.end(), e.begin(), e.end());
    }
  }
  return out;
}

const sim::BodySpec& body() {
  static const sim::BodySpec b = sim::loadBodySpec(kRoot + "/configs/robots/vlnce.yaml");
  return b;
}

void runOnce(benchmark::State& state, const std::vector<Episode>& episodes, int threads) {
  const std::string out = (fs::temp_directory_path() / "navbridge_bench_eval").string();
  std::size_t n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(out);
    // Fresh worlds: an empty plan cache, as a new run has.
    EvalWorlds worlds = EvalWorlds::fromWorldDirs(worldDirs(), body(), true, true);
    EvalOptions o;
    o.bridge.mode = BridgeMode::kPhysics;
    o.agent = "oracle";
    o.threads = threads;
    state.ResumeTiming();
    const EvalSummary s = runEvaluation(worlds, episodes, o, out);
    n += static_cast<std::size_t>(s.episodes);
  }
  fs::remove_all(out);
  state.counters["episodes_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}

void BM_EvalPhysicsOracle(benchmark::State& state) {
  static const std::vector<Episode> episodes = allEpisodes();
  runOnce(state, episodes, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_EvalPhysicsOracle)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

// 2,349 episodes (R2R val unseen's size): the bundled episodes repeated under new ids.
void BM_EvalR2RValUnseenSized(benchmark::State& state) {
  static const std::vector<Episode> episodes = [] {
    const std::vector<Episode> base = allEpisodes();
    std::vector<Episode> out;
    for (std::size_t i = 0; out.size() < 2349; ++i) {
      Episode e = base[i % base.size()];
      e.instr_id = "copy" + std::to_string(i / base.size()) + "_" + e.instr_id;
      out.push_back(std::move(e));
    }
    return out;
  }();
  runOnce(state, episodes, 0);
}
BENCHMARK(BM_EvalR2RValUnseenSized)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
