// MARVAL (agent/marval/): one agent step (collate + forward, batch 1) and one training step of
// the tiny model's size, on the feature layout eval gives it.
//
//   build/bin/bench_marval --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "agent/directions.h"
#include "agent/marval/checkpoint.h"
#include "agent/marval/inputs.h"
#include "agent/marval/model.h"
#include "agent/marval/threads.h"
#include "bridge/episode/observations.h"

namespace navbridge::agent::marval {
namespace {

constexpr int kFeatures = 128;

Observation observation(std::mt19937_64& rng, int candidates) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Observation obs;
  obs.heading_rad = 1.0;
  obs.views.resize(kViews);
  for (int k = 0; k < kViews; ++k) {
    bridge::setViewDirection(k, obs.heading_rad, 0.0, obs.views[static_cast<std::size_t>(k)]);
    for (int i = 0; i < kFeatures; ++i)
      obs.views[static_cast<std::size_t>(k)].feature.push_back(u(rng));
  }
  for (int c = 0; c < candidates; ++c) {
    Candidate cand;
    cand.rel_heading_rad = -2.0 + c;
    cand.heading_rad = std::fmod(obs.heading_rad + cand.rel_heading_rad + 6.3, 6.283185307);
    cand.direction_bin = directionBin(cand.heading_rad, 0.0);
    cand.rel_direction_bin = directionBin(cand.rel_heading_rad, 0.0);
    for (int i = 0; i < kFeatures; ++i) cand.feature.push_back(u(rng));
    obs.candidates.push_back(cand);
  }
  return obs;
}

// A step with `history` earlier steps, 5 candidates and a 60-token instruction.
StepSample sample(std::mt19937_64& rng, int history) {
  StepSample s;
  std::vector<int> tokens(60);
  for (auto& t : tokens) t = 4 + static_cast<int>(rng() % 250);
  s.tokens = std::make_shared<const std::vector<int>>(tokens);
  for (int h = 0; h < history; ++h) {
    const Observation past = observation(rng, 4);
    s.history.push_back(pastStepOf(past, panoOf(past, kFeatures), 1));
  }
  const Observation obs = observation(rng, 5);
  s.pano = panoOf(obs, kFeatures);
  s.candidates = candidatesOf(obs, kFeatures);
  s.target = 2;
  s.progress = 5;
  return s;
}

ModelConfig tiny() {
  ModelConfig c;  // the defaults are marval_tiny's sizes
  c.vocab_size = 260;
  c.max_history = 16;
  return c;
}

// An agent step: what MarvalAgent::act costs (collate + forward, no gradients), by history length.
void BM_AgentStep(benchmark::State& state) {
  setComputeThreads(1, 1);  // as under --agent marval:
  torch::manual_seed(1);
  MarvalModel model(tiny());
  model->eval();
  std::mt19937_64 rng(1);
  const StepSample s = sample(rng, static_cast<int>(state.range(0)));
  torch::NoGradGuard no_grad;
  for (auto _ : state) {
    const Output out = model->forward(collate({&s}, tiny()));
    benchmark::DoNotOptimize(out.combined_logits.argmax(1).item<std::int64_t>());
  }
}
BENCHMARK(BM_AgentStep)->Arg(0)->Arg(6)->Arg(15)->Unit(benchmark::kMillisecond);

// A training step of 64 samples (8 episodes x 8 steps), forward + backward + AdamW, with
// (libtorch threads, BLAS threads); navbridge train uses (1, 2) on two cores (threads.h).
void BM_TrainStep(benchmark::State& state) {
  setComputeThreads(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  torch::manual_seed(1);
  MarvalModel model(tiny());
  model->train();
  torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(5e-4));
  std::mt19937_64 rng(2);
  std::vector<StepSample> samples;
  for (int e = 0; e < 8; ++e) {
    for (int t = 0; t < 8; ++t) samples.push_back(sample(rng, t));
  }
  std::vector<const StepSample*> ptrs;
  for (const auto& s : samples) ptrs.push_back(&s);
  for (auto _ : state) {
    const Batch batch = collate(ptrs, tiny(), {0.15, &rng});
    const Output out = model->forward(batch);
    const Losses l = model->losses(batch, out);
    opt.zero_grad();
    l.total.backward();
    opt.step();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(samples.size()));
}
BENCHMARK(BM_TrainStep)
    ->Args({2, 2})
    ->Args({2, 1})
    ->Args({1, 2})
    ->ArgNames({"torch", "blas"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace navbridge::agent::marval

BENCHMARK_MAIN();
