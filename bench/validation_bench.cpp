// Benchmarks of trajectory validation (docs/validate.md):
//   every edge of a bundled world's graph for one body, on 1 and 2 threads.
//
//   build/bin/bench_validation --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
// Issue targets: a Matterport3D-sized graph (~240 edges) <= 0.5 s on one core; the 21,468
// edges of the 90 real graphs <= 60 s on 2 cores. The per-edge rate printed here scales to
// both (edges_per_second).

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "bridge/run/validation.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"

namespace {

using namespace navbridge;
using namespace navbridge::bridge;

void BM_ValidateGraph(benchmark::State& state, const char* world_name, const char* robot) {
  const std::string root = NAVBRIDGE_SOURCE_DIR;
  const World world = loadWorld(root + "/worlds/" + world_name);
  const sim::BodySpec body = sim::loadBodySpec(root + "/configs/robots/" + robot + ".yaml");
  const sim::CollisionWorld collision(*world.scene);
  ValidationConfig config;
  config.threads = static_cast<unsigned>(state.range(0));
  std::size_t edges = 0;
  for (auto _ : state) {
    const GraphValidation v = validateGraph(collision, *world.graph, body, config, world.objects);
    edges += v.edges.size();
  }
  state.counters["edges_per_second"] =
      benchmark::Counter(static_cast<double>(edges), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_ValidateGraph, house0002_vlnce, "house0002", "vlnce")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_ValidateGraph, house0002_fetch, "house0002", "fetch")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_ValidateGraph, house0003_vlnce, "house0003", "vlnce")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The equivalent of the 90 Matterport3D graphs: the bundled worlds' graphs validated over and
// over until 21,468 edges (the real graphs' count) are done, on 2 threads, vlnce body.
void BM_Validate21kEdges(benchmark::State& state) {
  const std::string root = NAVBRIDGE_SOURCE_DIR;
  const sim::BodySpec body = sim::loadBodySpec(root + "/configs/robots/vlnce.yaml");
  std::vector<World> worlds;
  std::vector<std::unique_ptr<sim::CollisionWorld>> collision;
  for (const char* name : {"house0001", "house0002", "house0003", "house0004", "house0005"}) {
    worlds.push_back(loadWorld(root + "/worlds/" + name));
    collision.push_back(std::make_unique<sim::CollisionWorld>(*worlds.back().scene));
  }
  ValidationConfig config;
  config.threads = 2;
  for (auto _ : state) {
    std::size_t edges = 0;
    for (std::size_t k = 0; edges < 21468; k = (k + 1) % worlds.size()) {
      edges += validateGraph(*collision[k], *worlds[k].graph, body, config, worlds[k].objects)
                   .edges.size();
    }
    state.counters["edges"] = static_cast<double>(edges);
  }
}
BENCHMARK(BM_Validate21kEdges)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
