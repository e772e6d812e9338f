// Building a navigation graph (bridge/authoring/graph_build.h) for the vlnce body on one thread,
// with the shipped defaults: walkable grid, Poisson panoramas, geodesics and scores, rule OR MST,
// records.
//
// Scenes: the two real scenes of ../shared/data/scenes (aws_small_house, 146 k triangles;
// gazebo_willowgarage, 58 x 49 m) when present, and always the generated 40 x 40 m block of 64
// furnished rooms (tests/common/scene_fixtures.h largeScene). Loading the mesh and building the
// collision hierarchy are not timed. Budget: <= 10 s per ../shared scene on one core (median).
//
//   bench_graph_build --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "bridge/authoring/graph_build.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/scene.h"
#include "tests/common/scene_fixtures.h"

namespace navbridge::bridge {
namespace {

sim::BodySpec vlnce() {
  sim::BodySpec b;  // the defaults are the vlnce body
  b.name = "vlnce";
  return b;
}

struct Loaded {
  sim::Scene scene;
  std::unique_ptr<sim::CollisionWorld> world;
};

// Wall-clock seconds of each stage (from the progress reports of the last run): floor rays,
// body clearance (isFree per floor cell), geodesics and scores, edge plans (the planner checks,
// with the edge selection before them), visibility (line of sight between all camera pairs);
// what follows is "rest_s".
void run(benchmark::State& state, const Loaded& l) {
  GraphBuildConfig config;  // one thread
  BuiltGraph g;
  using Clock = std::chrono::steady_clock;
  std::map<std::string, Clock::time_point> last;
  Clock::time_point start;
  Clock::time_point end;
  for (auto _ : state) {
    last.clear();
    start = Clock::now();
    g = buildGraph(
        l.scene, *l.world, vlnce(), config, nullptr,
        [&](const char* stage, std::size_t, std::size_t) { last[stage] = Clock::now(); });
    end = Clock::now();
    benchmark::DoNotOptimize(g.records.data());
  }
  Clock::time_point prev = start;
  for (const char* stage :
       {"floor rays", "body clearance", "geodesics", "edge plans", "visibility"}) {
    const auto it = last.find(stage);
    if (it == last.end()) continue;
    std::string name = std::string(stage) + "_s";
    std::replace(name.begin(), name.end(), ' ', '_');
    state.counters[name] = std::chrono::duration<double>(it->second - prev).count();
    prev = it->second;
  }
  state.counters["rest_s"] = std::chrono::duration<double>(end - prev).count();
  state.counters["nodes"] = g.stats.nodes;
  state.counters["edges"] = g.stats.edges;
  state.counters["walkable_m2"] = g.walkable_area_m2;
  state.counters["triangles"] = static_cast<double>(l.scene.triangleCount());
}

void realScene(benchmark::State& state, const std::string& file) {
  const std::string path = std::string(NAVBRIDGE_SHARED_DIR) + "/data/scenes/" + file;
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("absent: " + path).c_str());
    return;
  }
  static std::map<std::string, std::unique_ptr<Loaded>> cache;
  auto& l = cache[file];
  if (!l) {
    l = std::make_unique<Loaded>();
    sim::SceneLoadOptions load;
    load.up_axis = sim::UpAxis::kY;
    l->scene = sim::loadScene(path, load);
    l->world = std::make_unique<sim::CollisionWorld>(l->scene);
  }
  run(state, *l);
}

void BM_GraphBuildSmallHouse(benchmark::State& state) {
  realScene(state, "aws_small_house/small_house.glb");
}
void BM_GraphBuildWillowGarage(benchmark::State& state) {
  realScene(state, "gazebo_willowgarage/willowgarage.glb");
}
void BM_GraphBuildLargeFixture(benchmark::State& state) {
  static const Loaded l = [] {
    Loaded x;
    x.scene = testing::largeScene();
    x.world = std::make_unique<sim::CollisionWorld>(x.scene);
    return x;
  }();
  run(state, l);
}

BENCHMARK(BM_GraphBuildSmallHouse)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_GraphBuildWillowGarage)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_GraphBuildLargeFixture)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace navbridge::bridge

BENCHMARK_MAIN();
