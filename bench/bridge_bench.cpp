// Benchmarks of the bridge on the bundled worlds (docs/benchmarks.md):
//   plan one graph edge, cold (no cache) and cached;
//   whole episodes of the oracle in physics, kinematic and teleport modes (episodes/s and, for
//   teleport, agent actions/s);
//   whole episodes of the low-level oracle (VLN-CE FORWARD / TURN moves) in physics mode, on
//   one and on two threads (a runner each, real time).
//
//   build/bin/bench_bridge --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <memory>

#include "agent/lowlevel_oracle.h"
#include "agent/oracle_agent.h"
#include "agent/replay_agent.h"
#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/motion/planner.h"
#include "bridge/run/nav_graph_view.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/physics.h"

namespace {

using namespace navbridge;
using namespace navbridge::bridge;

const std::string kRoot = NAVBRIDGE_SOURCE_DIR;

struct Loaded {
  World world = loadWorld(kRoot + "/worlds/house0002");
  sim::BodySpec body = sim::loadBodySpec(kRoot + "/configs/robots/vlnce.yaml");
  sim::CollisionWorld collision{*world.scene};
  sim::PhysicsScene physics{*world.scene};
  std::vector<Episode> episodes = loadEpisodes(world.episodesPath("train_r2r"));
  EmbodiedWorld embodied() const {
    EmbodiedWorld w;
    w.name = world.name();
    w.graph = world.graph.get();
    w.collision = &collision;
    w.physics = &physics;
    w.body = body;
    return w;
  }
};

const Loaded& loaded() {
  static const Loaded l;
  return l;
}

// Every directed edge of the world's graph, planned from node floor point to node floor point.
void BM_PlanEdgeCold(benchmark::State& state) {
  const Loaded& l = loaded();
  const Planner planner(l.collision, l.body);
  const NavGraph& g = *l.world.graph;
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < g.size(); ++i) {
    for (int j : g.neighbours(i)) edges.emplace_back(i, j);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const auto [a, b] = edges[k++ % edges.size()];
    benchmark::DoNotOptimize(planner.plan(g.floorPoint(a), g.floorPoint(b), k).length_m);
  }
  state.SetLabel(std::to_string(edges.size()) + " edges of " + l.world.name());
}
BENCHMARK(BM_PlanEdgeCold)->Unit(benchmark::kMicrosecond);

void BM_PlanEdgeCached(benchmark::State& state) {
  const Loaded& l = loaded();
  const Planner planner(l.collision, l.body);
  const NavGraph& g = *l.world.graph;
  PlanCache cache;
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < g.size(); ++i) {
    for (int j : g.neighbours(i)) {
      edges.emplace_back(i, j);
      cache.store(i, j, planner.plan(g.floorPoint(i), g.floorPoint(j), 1));
    }
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const auto [a, b] = edges[k++ % edges.size()];
    benchmark::DoNotOptimize(cache.find(a, b)->length_m);
  }
}
BENCHMARK(BM_PlanEdgeCached);

// Oracle episodes in one mode; the plan cache is warm after the first pass, as in a real run.
void runEpisodes(benchmark::State& state, BridgeMode mode) {
  const Loaded& l = loaded();
  const EmbodiedWorld w = l.embodied();
  BridgeConfig cfg;
  cfg.mode = mode;
  EpisodeRunner runner(w, cfg);
  NavGraphView view(*w.graph);
  std::size_t k = 0;
  std::int64_t actions = 0;
  for (auto _ : state) {
    const Episode& e = l.episodes[k++ % l.episodes.size()];
    agent::OracleAgent oracle(view, e.path);
    const EpisodeRecord r = runner.run(e, oracle, k);
    actions += static_cast<std::int64_t>(r.actions.size()) + 1;  // the STOP too
    benchmark::DoNotOptimize(r.continuous.success);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["actions_per_s"] =
      benchmark::Counter(static_cast<double>(actions), benchmark::Counter::kIsRate);
}

void BM_EpisodePhysics(benchmark::State& state) { runEpisodes(state, BridgeMode::kPhysics); }
void BM_EpisodeKinematic(benchmark::State& state) { runEpisodes(state, BridgeMode::kKinematic); }
void BM_EpisodeTeleport(benchmark::State& state) { runEpisodes(state, BridgeMode::kTeleport); }
BENCHMARK(BM_EpisodePhysics)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeKinematic)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeTeleport)->Unit(benchmark::kMicrosecond);

// Low-level oracle episodes in physics mode (about 55 actions each on this world's R2R
// episodes, VLN-CE's length): episodes/s and actions/s; each thread has its own runner.
void BM_EpisodeLowLevelPhysics(benchmark::State& state) {
  const Loaded& l = loaded();
  const EmbodiedWorld w = l.embodied();
  BridgeConfig cfg;
  cfg.mode = BridgeMode::kPhysics;
  EpisodeRunner runner(w, cfg);
  std::size_t k = static_cast<std::size_t>(state.thread_index());
  std::int64_t actions = 0;
  for (auto _ : state) {
    const Episode& e = l.episodes[k % l.episodes.size()];
    k += static_cast<std::size_t>(state.threads());
    agent::LowLevelOracleAgent oracle;
    const EpisodeRecord r = runner.run(e, oracle, k);
    actions += static_cast<std::int64_t>(r.actions.size()) + 1;  // the STOP too
    benchmark::DoNotOptimize(r.continuous.success);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["actions_per_s"] =
      benchmark::Counter(static_cast<double>(actions), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EpisodeLowLevelPhysics)
    ->Unit(benchmark::kMillisecond)
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime();

// Per-action cost of teleport mode: a random walk of 1,000 actions per episode, so that the
// per-episode work (metrics) is spread thin.
void BM_TeleportActions(benchmark::State& state) {
  const Loaded& l = loaded();
  const EmbodiedWorld w = l.embodied();
  BridgeConfig cfg;
  cfg.mode = BridgeMode::kTeleport;
  cfg.max_actions = 1000;
  EpisodeRunner runner(w, cfg);
  std::int64_t actions = 0;
  std::uint64_t k = 0;
  for (auto _ : state) {
    agent::RandomAgent walker(0.0);
    ++k;
    const EpisodeRecord r = runner.run(l.episodes[k % l.episodes.size()], walker, k);
    actions += static_cast<std::int64_t>(r.actions.size());
  }
  state.SetItemsProcessed(actions);
}
BENCHMARK(BM_TeleportActions)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
