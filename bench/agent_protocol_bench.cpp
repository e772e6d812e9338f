// The cost of the cmd: protocol's features (docs/agent-protocol.md, version 3): encoding one step
// message with the 36 views' features and the candidates' as base64 of float32, and sending it
// down a pipe to a reader that drains it (what AgentProcess::send does with the agent's stdin);
// and of version 4's images (the egocentric RGB and depth arrays as base64).
//
//   build/bin/bench_agent_protocol [--benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true]
//
// Budget (docs/benchmarks.md): encoding + sending 36 feature vectors <= 1 ms a step for the
// feature sizes in use (128 built-in/semantic, 512 CLIP, 2048 ResNet-152). The version-2 message
// (no features) is the baseline.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstring>
#include <thread>

#include "agent/external_agent.h"
#include "sim/core/base64.h"

namespace {

using namespace navbridge::agent;

constexpr int kCandidates = 5;  // about R2R's mean number of neighbours

Observation observation(int size) {
  Observation obs;
  obs.step = 3;
  obs.viewpoint_id = "0123456789abcdef0123456789abcdef";
  obs.heading_rad = 1.25;
  obs.features_source = "rendered";
  obs.views.resize(36);
  for (int v = 0; v < 36; ++v) {
    auto& f = obs.views[static_cast<std::size_t>(v)].feature;
    for (int d = 0; d < size; ++d) f.push_back(0.001f * static_cast<float>(v * size + d));
  }
  for (int k = 0; k < kCandidates; ++k) {
    Candidate c;
    c.viewpoint_id = "fedcba9876543210fedcba987654321" + std::to_string(k);
    c.rel_heading_rad = -1.0 + 0.5 * k;
    c.distance_m = 2.0;
    c.feature = obs.views[static_cast<std::size_t>(k)].feature;
    obs.candidates.push_back(std::move(c));
  }
  ActionFeedback last;
  last.target = obs.viewpoint_id;
  last.outcome = "reached";
  obs.last = last;
  return obs;
}

const std::vector<std::string> kHistory = {"a0", "a1", "a2"};

void BM_StepMessage(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const bool features = size > 0;
  const Observation obs = observation(features ? size : 1);
  std::size_t bytes = 0;
  std::string m;  // reused, as ExternalAgent reuses its buffer
  for (auto _ : state) {
    stepMessage(obs, "4522_0", kHistory, features ? 3 : 2, AgentRequests{features}, m);
    bytes = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["message_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_StepMessage)->Arg(0)->Arg(128)->Arg(512)->Arg(2048)->Unit(benchmark::kMicrosecond);

// The base64 of the 36 views alone (36 x D float32).
void BM_Float32Base64(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(36 * state.range(0));
  std::vector<float> values(n);
  for (std::size_t i = 0; i < n; ++i) values[i] = 0.001f * static_cast<float>(i);
  for (auto _ : state) {
    const std::string b = navbridge::float32Base64(values.data(), values.size());
    benchmark::DoNotOptimize(b.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n * 4));
}
BENCHMARK(BM_Float32Base64)->Arg(128)->Arg(512)->Arg(2048)->Unit(benchmark::kMicrosecond);

// Version 4's images (docs/agent-protocol.md): a lowlevel agent's step with the egocentric view
// of Arg x Arg pixels, RGB (Arg 1 = 1) or RGB and depth (Arg 1 = 2), as base64 of the raw arrays;
// Arg 0 = 0 is the same step without images (the baseline).
void BM_StepMessageImages(benchmark::State& state) {
  const int px = static_cast<int>(state.range(0));
  Observation obs = observation(1);
  obs.views.clear();
  obs.candidates.clear();
  AgentRequests r;
  r.space = ActionSpace::kLowLevel;
  if (px > 0) {
    const auto pixels = static_cast<std::size_t>(px) * static_cast<std::size_t>(px);
    obs.image.width = obs.image.height = px;
    obs.image.rgb.resize(3 * pixels);
    for (std::size_t i = 0; i < obs.image.rgb.size(); ++i)
      obs.image.rgb[i] = static_cast<std::uint8_t>(i * 7);
    r.rgb = true;
    if (state.range(1) == 2) {
      obs.image.depth_m.resize(pixels);
      for (std::size_t i = 0; i < pixels; ++i)
        obs.image.depth_m[i] = 0.01f * static_cast<float>(i % 1000);
      r.depth = true;
    }
  }
  std::size_t bytes = 0;
  std::string m;  // reused, as ExternalAgent reuses its buffer
  for (auto _ : state) {
    stepMessage(obs, "4522_0", kHistory, 4, r, m);
    bytes = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["message_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_StepMessageImages)
    ->Args({0, 1})
    ->Args({224, 1})
    ->Args({224, 2})
    ->Unit(benchmark::kMicrosecond);

// Encoding and writing the line to a pipe whose other end a thread reads and drops.
void BM_StepMessageSent(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const bool features = size > 0;
  const Observation obs = observation(features ? size : 1);
  int fds[2];
  if (::pipe(fds) != 0) {
    state.SkipWithError("pipe failed");
    return;
  }
  std::thread reader([fd = fds[0]] {
    char buf[65536];
    while (::read(fd, buf, sizeof buf) > 0) {
    }
  });
  std::string m;
  for (auto _ : state) {
    stepMessage(obs, "4522_0", kHistory, features ? 3 : 2, AgentRequests{features}, m);
    m += '\n';
    std::size_t done = 0;
    while (done < m.size()) {
      const ssize_t n = ::write(fds[1], m.data() + done, m.size() - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
  }
  ::close(fds[1]);
  reader.join();
  ::close(fds[0]);
}
BENCHMARK(BM_StepMessageSent)
    ->Arg(0)
    ->Arg(128)
    ->Arg(512)
    ->Arg(2048)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
