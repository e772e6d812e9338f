// Benchmarks of whole evaluation runs (docs/benchmarks.md, docs/scale.md): physics-mode oracle
// runs over every bundled world's episodes with 1 and 2 worker threads (episodes/s), and an
// R2R val-unseen-sized run (2,349 episodes, physics, no rendering) on all cores; and the same run
// rendered (36 views at 224 x 224 and the candidates' views, builtin features, in every
// observation), whole or its first N episodes (the rendered-run budget, issue 24).
//
//   build/bin/bench_eval --benchmark_filter='Oracle|Sized/' --benchmark_repetitions=3
//       --benchmark_report_aggregates_only=true   (one command line)
//   LP_NUM_THREADS=0 build/bin/bench_eval --benchmark_filter=Rendered/episodes:300
//
// The rendered runs report the CPU time of the whole process (all worker threads), so on a
// shared machine CPU / cores is what the run takes on idle cores.
//
// Each iteration is a fresh run (a new plan cache: edge plans are planned again), written to a
// temporary folder. The ratio threads:2 / threads:1 is the parallel speed-up.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bridge/episode/observations.h"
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
  for (const char* w : {"house0001", "house0002", "house0003", "house0004", "house0005"})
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

void runOnce(benchmark::State& state, const std::vector<Episode>& episodes, int threads,
             bool render = false) {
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
    if (render) {
      // The scenes the views are drawn from, as eval --render --features builtin loads them.
      auto rendering = std::make_shared<ObservationRendering>(ObservationConfig{});
      for (const auto& dir : worldDirs()) {
        World w = loadWorld(dir);
        rendering->addScene(w.name(), std::make_shared<const sim::Scene>(std::move(*w.scene)));
      }
      o.bridge.rendering = rendering;
    }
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
const std::vector<Episode>& r2rValUnseenSized() {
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
  return episodes;
}

void BM_EvalR2RValUnseenSized(benchmark::State& state) { runOnce(state, r2rValUnseenSized(), 0); }
BENCHMARK(BM_EvalR2RValUnseenSized)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// The same run rendered: range(0) of its episodes (2349: all of it), evenly spaced through the
// list (episode i * 2349 / N), so that a subset keeps the whole run's mix of worlds and sets.
void BM_EvalR2RValUnseenSizedRendered(benchmark::State& state) {
  const std::vector<Episode>& all = r2rValUnseenSized();
  const std::size_t n = std::min(all.size(), static_cast<std::size_t>(state.range(0)));
  std::vector<Episode> episodes;
  for (std::size_t i = 0; i < n; ++i) episodes.push_back(all[i * all.size() / n]);
  runOnce(state, episodes, 0, true);
}
BENCHMARK(BM_EvalR2RValUnseenSizedRendered)
    ->ArgName("episodes")
    ->Arg(2349)
    ->Arg(300)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
