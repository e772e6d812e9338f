// Benchmarks of the data layer: loading the 90 Matterport3D graphs and scoring 10,000 episodes.
//
//   build/bin/bench_graph [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
//
// Budgets (docs/benchmarks.md): load all 90 graphs <= 0.5 s; score 10,000 episodes <= 1 s
// after the graphs are loaded. Needs ../shared/data/mp3d-connectivity; without it the
// benchmarks report an error and skip.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "bridge/graph/episodes.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/metrics/scoring.h"

namespace {

using namespace navbridge::bridge;

const std::string kDir = std::string(NAVBRIDGE_SHARED_DIR) + "/data/mp3d-connectivity";

bool haveData(benchmark::State& state) {
  if (std::filesystem::exists(kDir + "/scans.txt")) return true;
  state.SkipWithError("../shared/data/mp3d-connectivity is absent");
  return false;
}

void BM_LoadAllGraphs(benchmark::State& state) {
  if (!haveData(state)) return;
  const auto threads = static_cast<unsigned>(state.range(0));
  for (auto _ : state) {
    auto set = NavGraphSet::load(kDir, {}, threads);
    benchmark::DoNotOptimize(set.size());
  }
}
BENCHMARK(BM_LoadAllGraphs)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// 10,000 episodes spread over all scans: shortest-path references of 4-7 nodes and predictions
// that follow a random walk of 3-10 moves with repeated entries (turns), as submissions do.
struct Workload {
  std::vector<Episode> episodes;
  std::vector<Prediction> predictions;
};

Workload makeWorkload(const NavGraphSet& set, int count) {
  Workload w;
  std::mt19937_64 rng(7);
  const auto& ids = set.scanIds();
  while (static_cast<int>(w.episodes.size()) < count) {
    const NavGraph& g = set.scan(ids[rng() % ids.size()]);
    const int s = static_cast<int>(rng() % static_cast<unsigned>(g.size()));
    const int t = static_cast<int>(rng() % static_cast<unsigned>(g.size()));
    if (!g.included(s) || !g.included(t)) continue;
    const auto path = g.shortestPath(s, t);
    if (path.size() < 4 || path.size() > 7) continue;
    Episode e;
    e.instr_id = std::to_string(w.episodes.size()) + "_0";
    e.scan = g.scanId();
    for (int i : path) e.path.push_back(g.viewpointId(i));
    e.source = "bench";
    Prediction p;
    p.instr_id = e.instr_id;
    int at = s;
    const int moves = 3 + static_cast<int>(rng() % 8);
    for (int k = 0; k <= moves; ++k) {
      p.viewpoints.push_back(g.viewpointId(at));
      if (rng() % 3 == 0) p.viewpoints.push_back(g.viewpointId(at));
      const auto nb = g.neighbours(at);
      if (!nb.empty()) at = nb[rng() % nb.size()];
    }
    w.episodes.push_back(std::move(e));
    w.predictions.push_back(std::move(p));
  }
  return w;
}

void BM_Score10k(benchmark::State& state) {
  if (!haveData(state)) return;
  const auto set = NavGraphSet::load(kDir);
  const Workload w = makeWorkload(set, 10000);
  for (auto _ : state) {
    const auto r = scoreSubmission(set, w.episodes, w.predictions, "bench", {});
    benchmark::DoNotOptimize(r.overall.means.data());
  }
  state.SetItemsProcessed(state.iterations() * 10000);
}
BENCHMARK(BM_Score10k)->Unit(benchmark::kMillisecond);

// The same, including the one-off shortest-path computation of every scan (first use after
// loading), but not the loading itself.
void BM_Score10kColdPaths(benchmark::State& state) {
  if (!haveData(state)) return;
  for (auto _ : state) {
    state.PauseTiming();
    const auto set = NavGraphSet::load(kDir);
    Workload w;
    {
      // Build the workload on a separate set so that this set's caches stay cold.
      const auto other = NavGraphSet::load(kDir);
      w = makeWorkload(other, 10000);
    }
    state.ResumeTiming();
    const auto r = scoreSubmission(set, w.episodes, w.predictions, "bench", {});
    benchmark::DoNotOptimize(r.overall.means.data());
  }
}
BENCHMARK(BM_Score10kColdPaths)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
