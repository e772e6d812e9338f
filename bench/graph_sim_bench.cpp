// GraphSim hot path: makeAction on a random walk (no rendering).
//
// Runs on the real Matterport3D scan 17DRP5sb8fy when ../shared/data/mp3d-connectivity is present,
// otherwise on a generated 20 x 20 grid with 8-neighbour edges. The label says which.
//
//   bench_graph_sim --benchmark_filter=BM_MakeAction

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bridge/graph/graph_sim.h"
#include "bridge/graph/nav_graph.h"
#include "sim/core/angles.h"

namespace navbridge::bridge {
namespace {

constexpr const char* kRealScan = "17DRP5sb8fy";

std::string idOf(int i) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%032x", static_cast<unsigned>(i));
  return buf;
}

std::unique_ptr<NavGraph> makeGrid(int side) {
  const int n = side * side;
  std::vector<ViewpointRecord> r(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    ViewpointRecord& v = r[static_cast<std::size_t>(i)];
    v.image_id = idOf(i);
    const double x = 2.0 * (i % side);
    const double y = 2.0 * (i / side);
    v.pose = {1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, 1.5, 0, 0, 0, 1};
    v.visible.assign(static_cast<std::size_t>(n), false);
    v.unobstructed.assign(static_cast<std::size_t>(n), false);
    v.height = 1.5;
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int dx = std::abs(i % side - j % side);
      const int dy = std::abs(i / side - j / side);
      if (i != j && dx <= 1 && dy <= 1) {
        r[static_cast<std::size_t>(i)].unobstructed[static_cast<std::size_t>(j)] = true;
      }
    }
  }
  return std::make_unique<NavGraph>("grid20", std::move(r), "generated grid");
}

struct World {
  NavGraphSet graphs;
  std::string scan;
  std::string start;
};

const World& world() {
  static const World w = [] {
    World out;
    const std::string dir = std::string(NAVBRIDGE_SHARED_DIR) + "/data/mp3d-connectivity";
    if (std::filesystem::exists(dir + "/" + kRealScan + "_connectivity.json")) {
      out.graphs = NavGraphSet::load(dir, {kRealScan}, 1);
      out.scan = kRealScan;
    } else {
      out.graphs.add(makeGrid(20));
      out.scan = "grid20";
    }
    const NavGraph& g = out.graphs.scan(out.scan);
    for (int i = 0; i < g.size(); ++i) {
      if (g.included(i) && !g.neighbours(i).empty()) {
        out.start = g.viewpointId(i);
        break;
      }
    }
    return out;
  }();
  return w;
}

enum Mode { kDefault = 0, kR2R = 1, kUnrestricted = 2 };

GraphSimConfig configFor(int mode, int batch) {
  GraphSimConfig cfg;
  cfg.batch_size = batch;
  if (mode == kR2R) {  // the R2R EnvBatch setup (spec §2.8)
    cfg.discretized_views = true;
    cfg.camera_width_px = 640;
    cfg.camera_height_px = 480;
    cfg.vfov_rad = degToRad(60);
  }
  if (mode == kUnrestricted) cfg.restricted_navigation = false;
  return cfg;
}

// Pre-drawn random numbers, so the timed loop measures the simulator, not the generator.
struct Draws {
  std::vector<double> pick, heading, elevation;
  explicit Draws(std::size_t n) {
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      pick.push_back(u(rng));
      // Turn on about half the steps, so a restricted agent keeps finding new neighbours.
      heading.push_back(u(rng) < 0.5 ? 0.0 : (u(rng) - 0.5) * 2.0);
      elevation.push_back(u(rng) < 0.8 ? 0.0 : (u(rng) - 0.5) * 0.5);
    }
  }
};

// One makeAction per iteration, batch 1: a random candidate (0 = stay) and a random turn.
void BM_MakeAction(benchmark::State& state) {
  const World& w = world();
  const int mode = static_cast<int>(state.range(0));
  GraphSim sim(w.graphs, configFor(mode, 1));
  sim.newEpisode({w.scan}, {w.start}, {0.0}, {0.0});
  const Draws draws(4096);
  std::vector<int> index(1);
  std::vector<double> dh(1);
  std::vector<double> de(1);
  const SimState& s = sim.getState()[0];
  std::size_t k = 0;
  for (auto _ : state) {
    const auto n = static_cast<int>(s.navigableLocations.size());
    index[0] = std::min(static_cast<int>(draws.pick[k] * n), n - 1);
    dh[0] = draws.heading[k];
    de[0] = draws.elevation[k];
    k = (k + 1) & 4095;
    sim.makeAction(index, dh, de);
    benchmark::DoNotOptimize(s.navigableLocations.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(w.scan);
}
BENCHMARK(BM_MakeAction)->ArgName("mode")->Arg(kDefault)->Arg(kR2R)->Arg(kUnrestricted);

// One makeAction per iteration for a batch of agents; items are agent-steps.
void BM_MakeActionBatch(benchmark::State& state) {
  const World& w = world();
  const int batch = static_cast<int>(state.range(0));
  const auto b = static_cast<std::size_t>(batch);
  GraphSim sim(w.graphs, configFor(kDefault, batch));
  sim.newEpisode(std::vector<std::string>(b, w.scan), std::vector<std::string>(b, w.start),
                 std::vector<double>(b, 0.0), std::vector<double>(b, 0.0));
  const Draws draws(4096);
  std::vector<int> index(b);
  std::vector<double> dh(b);
  std::vector<double> de(b);
  std::size_t k = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < b; ++i) {
      const auto n = static_cast<int>(sim.getState()[i].navigableLocations.size());
      index[i] = std::min(static_cast<int>(draws.pick[k] * n), n - 1);
      dh[i] = draws.heading[k];
      de[i] = draws.elevation[k];
      k = (k + 1) & 4095;
    }
    sim.makeAction(index, dh, de);
    benchmark::DoNotOptimize(sim.getState().data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
  state.SetLabel(w.scan);
}
BENCHMARK(BM_MakeActionBatch)->Arg(8)->Arg(64);

// newEpisode on random included nodes (not a hot path; for reference).
void BM_NewEpisode(benchmark::State& state) {
  const World& w = world();
  const NavGraph& g = w.graphs.scan(w.scan);
  std::vector<std::string> ids;
  for (int i = 0; i < g.size(); ++i) {
    if (g.included(i)) ids.push_back(g.viewpointId(i));
  }
  GraphSim sim(w.graphs);
  std::vector<std::string> scan{w.scan};
  std::vector<std::string> vp(1);
  std::vector<double> h{0.5};
  std::vector<double> e{0.0};
  std::size_t k = 0;
  for (auto _ : state) {
    vp[0] = ids[k];
    k = (k + 1) % ids.size();
    sim.newEpisode(scan, vp, h, e);
    benchmark::DoNotOptimize(sim.getState().data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(w.scan);
}
BENCHMARK(BM_NewEpisode);

}  // namespace
}  // namespace navbridge::bridge

BENCHMARK_MAIN();
