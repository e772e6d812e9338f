#include "bridge/train/marval_train.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "agent/marval/marval_agent.h"
#include "agent/marval/threads.h"
#include "bridge/authoring/worldgen/worldgen.h"
#include "bridge/episode/observations.h"
#include "sim/core/error.h"
#include "sim/core/progress.h"
#include "sim/core/rng.h"

namespace navbridge::bridge {
namespace fs = std::filesystem;
namespace marval = agent::marval;

namespace {

std::string fnv(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

}  // namespace

void trainMarvalStage(marval::Policy& policy, const std::vector<MarvalWorld>& worlds,
                      const std::vector<MarvalTrajectory>& trajectories, const MarvalStage& stage,
                      std::uint64_t seed, int stage_index, int first_step,
                      const MarvalStageHooks& hooks) {
  if (stage.steps <= first_step || trajectories.empty()) return;
  auto& model = policy.model;
  model->train();
  // Two groups: the lookup tables (table_lr_scale, no weight decay) and the rest.
  std::vector<torch::Tensor> params, tables, rest;
  for (auto& p : model->parameters()) p.set_requires_grad(!stage.embeddings_only);
  if (stage.embeddings_only) {
    model->tokenEmbedding()->weight.set_requires_grad(true);
    tables.push_back(model->tokenEmbedding()->weight);
  } else {
    for (const auto& item : model->named_parameters()) {
      (marval::isLookupTable(item.key()) ? tables : rest).push_back(item.value());
    }
  }
  params = tables;
  params.insert(params.end(), rest.begin(), rest.end());
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(tables, std::make_unique<torch::optim::AdamWOptions>(
                                  torch::optim::AdamWOptions(stage.lr).weight_decay(0.0)));
  if (!rest.empty()) {
    groups.emplace_back(rest,
                        std::make_unique<torch::optim::AdamWOptions>(
                            torch::optim::AdamWOptions(stage.lr).weight_decay(stage.weight_decay)));
  }
  const double scales[2] = {stage.table_lr_scale, 1.0};
  torch::optim::AdamW optimizer(std::move(groups));
  if (first_step > 0 && !hooks.optimizer_file.empty() && fs::exists(hooks.optimizer_file)) {
    torch::load(optimizer, hooks.optimizer_file);
  }
  const MarvalBatchSampler sampler(trajectories, stage.bucket_tokens);
  for (int step = first_step; step < stage.steps; ++step) {
    std::mt19937_64 rng(combineSeed(combineSeed(seed, static_cast<std::uint64_t>(stage_index) + 1),
                                    static_cast<std::uint64_t>(step)));
    torch::manual_seed(combineSeed(seed, rng()));
    std::vector<marval::StepSample> samples;
    for (const std::size_t e : sampler.draw(stage.episodes_per_batch, rng)) {
      const MarvalTrajectory& t = trajectories[e];
      auto s = trajectorySamples(worlds[static_cast<std::size_t>(t.world)], t);
      for (auto& x : s) {
        if (x.target >= 0) samples.push_back(std::move(x));
      }
    }
    if (samples.empty()) continue;
    if (static_cast<int>(samples.size()) > stage.max_samples_per_batch) {
      random::shuffle(samples, rng);
      samples.resize(static_cast<std::size_t>(stage.max_samples_per_batch));
    }
    std::vector<const marval::StepSample*> ptrs;
    for (const auto& s : samples) ptrs.push_back(&s);
    const marval::Batch batch = marval::collate(ptrs, policy.config, {stage.mlm_probability, &rng});
    // Warm-up, then cosine decay to a tenth.
    const double warm = stage.warmup > 0 ? std::min(1.0, (step + 1.0) / stage.warmup) : 1.0;
    const double progress = static_cast<double>(step) / std::max(1, stage.steps - 1);
    const double lr = stage.lr * warm * (0.1 + 0.9 * 0.5 * (1.0 + std::cos(M_PI * progress)));
    for (std::size_t g = 0; g < optimizer.param_groups().size(); ++g) {
      static_cast<torch::optim::AdamWOptions&>(optimizer.param_groups()[g].options())
          .lr(lr * scales[g]);
    }
    const marval::Output out = model->forward(batch);
    const marval::Losses losses = model->losses(batch, out);
    optimizer.zero_grad();
    losses.total.backward();
    torch::nn::utils::clip_grad_norm_(params, 1.0);
    optimizer.step();
    if (hooks.on_step) {
      hooks.on_step(
          {step, losses.total.item<double>(), losses.accuracy, losses.mlm, losses.progress});
    }
    if (hooks.save && hooks.checkpoint_every > 0 && (step + 1) % hooks.checkpoint_every == 0 &&
        step + 1 < stage.steps) {
      hooks.save(step + 1, optimizer);
    }
  }
  for (auto& p : model->parameters()) p.set_requires_grad(true);
  model->eval();
}

namespace {

// Writes the generated worlds of `spec` that `dir` lacks; returns their folders.
std::vector<std::string> generateWorlds(const MarvalWorlds& spec, bool unseen,
                                        const std::string& dir, bool quiet) {
  std::vector<std::string> dirs;
  ProgressBar bar(static_cast<std::size_t>(spec.count), "worlds generated", quiet);
  for (int i = 0; i < spec.count; ++i) {
    worldgen::WorldgenOptions o;
    o.seed = spec.first_seed + static_cast<std::uint64_t>(i);
    o.floors = spec.two_storeys_every > 0 && (i + 1) % spec.two_storeys_every == 0 ? 2 : 1;
    o.min_rooms = o.floors == 2 ? std::max(spec.min_rooms, 8) : spec.min_rooms;
    o.max_rooms =
        o.floors == 2 ? std::max(o.min_rooms, std::min(spec.max_rooms, 12)) : spec.max_rooms;
    o.r2r_paths = spec.r2r;
    o.rxr_paths = spec.rxr;
    o.unseen = unseen;
    const std::string out = (fs::path(dir) / worldgen::defaultWorldName(o.seed)).string();
    if (!fs::exists(fs::path(out) / "world.yaml")) {
      try {
        worldgen::writeWorld(worldgen::generateWorld(o), out + ".tmp");
        fs::remove_all(out);
        fs::rename(out + ".tmp", out);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "navbridge train: skipping world seed %llu: %s\n",
                     static_cast<unsigned long long>(o.seed), e.what());
        bar.tick();
        continue;
      }
    }
    dirs.push_back(out);
    bar.tick();
  }
  bar.finish();
  return dirs;
}

struct LoadedWorlds {
  std::vector<MarvalWorld> worlds;
  std::vector<std::vector<Episode>> episodes;  // per world, of the sets asked for
};

// Loads worlds with their features (cached in cache_dir), on `threads` threads.
void loadWorlds(const std::vector<std::string>& dirs, const std::vector<std::string>& sets,
                const marval::FeatureSettings& features, const std::string& cache_dir, int threads,
                bool quiet, const char* what, LoadedWorlds& out) {
  const std::size_t first = out.worlds.size();
  out.worlds.resize(first + dirs.size());
  out.episodes.resize(first + dirs.size());
  ProgressBar bar(dirs.size(), what, quiet);
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto work = [&] {
    for (std::size_t i = next++; i < dirs.size(); i = next++) {
      try {
        const World w = loadWorld(dirs[i]);
        std::vector<Episode> episodes;
        for (const auto& [set, file] : w.spec.episodes) {
          (void)file;
          if (!sets.empty() && std::find(sets.begin(), sets.end(), set) == sets.end()) continue;
          auto more = loadEpisodes(w.episodesPath(set));
          episodes.insert(episodes.end(), more.begin(), more.end());
        }
        const std::string cache =
            cache_dir.empty() ? "" : (fs::path(cache_dir) / (w.name() + ".features")).string();
        out.worlds[first + i] = marvalWorldFeatures(w, features, cache);
        out.episodes[first + i] = std::move(episodes);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = dirs.size();
      }
      bar.tick();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  bar.finish();
  if (error) std::rethrow_exception(error);
}

std::vector<MarvalTrajectory> trajectoriesOf(const LoadedWorlds& lw, std::size_t first,
                                             std::size_t last, const marval::Tokenizer& tok,
                                             const marval::ModelConfig& config) {
  std::vector<MarvalTrajectory> out;
  for (std::size_t w = first; w < last; ++w) {
    for (const auto& e : lw.episodes[w]) {
      out.push_back(referenceTrajectory(lw.worlds[w], static_cast<int>(w), e, tok, config));
    }
  }
  return out;
}

// Teleport success rate of `policy` over `trajectories`.
double successRate(marval::Policy& policy, const std::vector<MarvalWorld>& worlds,
                   const std::vector<MarvalTrajectory>& trajectories, int max_actions) {
  if (trajectories.empty()) return 0.0;
  torch::NoGradGuard no_grad;
  policy.model->eval();
  int ok = 0;
  for (const auto& t : trajectories) {
    bool success = false;
    rollout(policy, worlds[static_cast<std::size_t>(t.world)], t, max_actions, false, &success);
    ok += success ? 1 : 0;
  }
  return static_cast<double>(ok) / static_cast<double>(trajectories.size());
}

std::vector<MarvalTrajectory> pickSome(std::vector<MarvalTrajectory> all, std::size_t n,
                                       std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  random::shuffle(all, rng);
  if (all.size() > n) all.resize(n);
  return all;
}

// Per-float mean and standard deviation (at least 0.01) of the views and candidate views of
// the first `n` worlds.
std::pair<torch::Tensor, torch::Tensor> featureStatistics(const std::vector<MarvalWorld>& worlds,
                                                          std::size_t n, int feature_size) {
  const auto f = static_cast<std::size_t>(feature_size);
  std::vector<double> sum(f, 0.0), sum2(f, 0.0);
  double count = 0.0;
  auto add = [&](const std::vector<float>& v) {
    for (std::size_t i = 0; i + f <= v.size(); i += f) {
      for (std::size_t k = 0; k < f; ++k) {
        sum[k] += v[i + k];
        sum2[k] += static_cast<double>(v[i + k]) * v[i + k];
      }
      count += 1.0;
    }
  };
  for (std::size_t w = 0; w < std::min(n, worlds.size()); ++w) {
    for (const auto& v : worlds[w].views) add(v);
    for (const auto& e : worlds[w].edges) add(e);
  }
  auto mean = torch::zeros({feature_size});
  auto std = torch::ones({feature_size});
  if (count > 0.0) {
    for (std::size_t k = 0; k < f; ++k) {
      const double m = sum[k] / count;
      const double var = std::max(0.0, sum2[k] / count - m * m);
      mean[static_cast<std::int64_t>(k)] = m;
      std[static_cast<std::int64_t>(k)] = std::max(0.01, std::sqrt(var));
    }
  }
  return {mean, std};
}

nlohmann::json trajectoryJson(const MarvalTrajectory& t, std::size_t source) {
  return {{"source", source}, {"nodes", t.nodes}, {"targets", t.targets}, {"progress", t.progress}};
}

}  // namespace

std::vector<std::string> trainMarval(const MarvalTrainConfig& c, const MarvalTrainOptions& o) {
  using clock = std::chrono::steady_clock;
  const bool quiet = o.quiet;
  auto log = [&](const std::string& line) {
    if (!quiet) std::printf("%s\n", line.c_str()), std::fflush(stdout);
  };
  // One libtorch thread, the cores to the BLAS: the measured best for training (threads.h).
  marval::setComputeThreads(1, c.threads);
  const fs::path work(c.work_dir);
  fs::create_directories(work / "worlds");
  fs::create_directories(work / "features");
  fs::create_directories(work / "state");
  // The state of a run belongs to one settings file.
  std::string settings_text;
  {
    std::ifstream in(c.source);
    std::stringstream ss;
    ss << in.rdbuf();
    settings_text = ss.str();
  }
  const std::string settings_hash = fnv(settings_text);

  // 1. Worlds and their views.
  const auto pre_dirs = generateWorlds(c.pretrain_worlds, false, (work / "worlds").string(), quiet);
  const auto val_dirs = generateWorlds(c.val_worlds, true, (work / "worlds").string(), quiet);
  LoadedWorlds lw;
  const std::string cache = (work / "features").string();
  loadWorlds(pre_dirs, {}, c.features, cache, c.threads, quiet, "pretraining worlds", lw);
  const std::size_t n_pre = lw.worlds.size();
  loadWorlds(c.finetune_worlds, c.finetune_sets, c.features, cache, c.threads, quiet,
             "fine-tuning worlds", lw);
  const std::size_t n_fine = lw.worlds.size();
  loadWorlds(val_dirs, {}, c.features, cache, c.threads, quiet, "validation worlds", lw);
  const std::size_t n_all = lw.worlds.size();

  // 2. The tokenizer, trained on the training instructions.
  const fs::path tok_file = work / "tokenizer.model";
  marval::Tokenizer tokenizer = [&] {
    if (fs::exists(tok_file)) {
      std::ifstream in(tok_file, std::ios::binary);
      std::stringstream ss;
      ss << in.rdbuf();
      return marval::Tokenizer::fromSerialized(ss.str(), tok_file.string());
    }
    std::vector<std::string> text;
    for (std::size_t w = 0; w < n_fine; ++w) {
      for (const auto& e : lw.episodes[w]) text.push_back(e.instruction);
    }
    marval::Tokenizer t = marval::Tokenizer::train(text, c.vocab_size);
    std::ofstream(tok_file, std::ios::binary) << t.serialized();
    return t;
  }();
  marval::ModelConfig mc = c.model;
  mc.vocab_size = tokenizer.vocabSize();
  mc.feature_size = lw.worlds.empty() ? kBuiltinFeatureSize : lw.worlds.front().feature_size;

  const auto pre = trajectoriesOf(lw, 0, n_pre, tokenizer, mc);
  const auto fine = trajectoriesOf(lw, n_pre, n_fine, tokenizer, mc);
  const auto val = pickSome(trajectoriesOf(lw, n_fine, n_all, tokenizer, mc),
                            static_cast<std::size_t>(c.val_episodes), c.seed);
  log(fmt::format(
      "navbridge train {}: {} pretraining worlds ({} episodes), {} fine-tuning "
      "worlds ({} episodes), {} validation episodes; vocabulary {}",
      c.name, n_pre, pre.size(), n_fine - n_pre, fine.size(), val.size(), mc.vocab_size));

  torch::manual_seed(c.seed);
  marval::Policy policy{c.name, mc, c.features, std::move(tokenizer), marval::MarvalModel(mc), {}};
  {
    // Standardise the features: class fractions of a few hundredths and depths of metres
    // would otherwise train at very different speeds.
    const auto [mean, std] = featureStatistics(lw.worlds, n_pre, mc.feature_size);
    policy.model->setFeatureStatistics(mean, std);
  }
  std::int64_t n_params = 0;
  for (const auto& p : policy.model->parameters()) n_params += p.numel();
  log(fmt::format("model: {} parameters, {} layers, width {}, {} heads", n_params, mc.layers,
                  mc.d_model, mc.heads));

  // 3. Resume.
  const fs::path state_file = work / "state" / "state.json";
  const fs::path model_file = work / "state" / "model.pt";
  const fs::path optim_file = work / "state" / "optimizer.pt";
  int stage0 = 0, step0 = 0;
  nlohmann::json history = nlohmann::json::array();
  if (fs::exists(state_file)) {
    std::ifstream in(state_file);
    const auto st = nlohmann::json::parse(in);
    if (st.value("settings", "") != settings_hash) {
      throw InputError(c.work_dir, "state/state.json",
                       "holds a run of other settings; delete the folder or choose another "
                       "work_dir");
    }
    stage0 = st.value("stage", 0);
    step0 = st.value("step", 0);
    history = st.value("stages", nlohmann::json::array());
    torch::load(policy.model, model_file.string());
    log(fmt::format("resuming at stage {} step {}", stage0, step0));
  }
  auto saveState = [&](int stage, int step, torch::optim::Optimizer* optimizer) {
    torch::save(policy.model, (model_file.string() + ".tmp"));
    fs::rename(model_file.string() + ".tmp", model_file);
    if (optimizer) {
      torch::save(*optimizer, optim_file.string() + ".tmp");
      fs::rename(optim_file.string() + ".tmp", optim_file);
    } else {
      fs::remove(optim_file);
    }
    const nlohmann::json st = {
        {"settings", settings_hash}, {"stage", stage}, {"step", step}, {"stages", history}};
    std::ofstream(state_file.string() + ".tmp") << st.dump(2);
    fs::rename(state_file.string() + ".tmp", state_file);
  };

  std::vector<std::string> summary;
  auto runStage = [&](int index, const char* name, const MarvalStage& stage,
                      const std::vector<MarvalTrajectory>& data) {
    if (index < stage0) return;
    const int first = index == stage0 ? step0 : 0;
    ProgressBar bar(static_cast<std::size_t>(stage.steps), std::string(name) + " steps", quiet);
    const auto t0 = clock::now();
    double loss_avg = 0.0, acc_avg = 0.0;
    int seen = 0;
    MarvalStageHooks hooks;
    hooks.checkpoint_every = c.checkpoint_every;
    hooks.optimizer_file = optim_file.string();
    hooks.save = [&](int next, torch::optim::Optimizer& opt) { saveState(index, next, &opt); };
    hooks.on_step = [&](const MarvalStepStats& s) {
      const double a = seen == 0 ? 1.0 : 0.05;
      loss_avg = (1 - a) * loss_avg + a * s.loss;
      acc_avg = (1 - a) * acc_avg + a * s.accuracy;
      ++seen;
      const double rate =
          seen / std::max(1e-9, std::chrono::duration<double>(clock::now() - t0).count());
      bar.setStatus(fmt::format("loss {:.3f} acc {:.3f} {:.2f} step/s", loss_avg, acc_avg, rate));
      bar.update(static_cast<std::size_t>(s.step + 1));
      if ((s.step + 1) % c.log_every == 0 || s.step + 1 == stage.steps) {
        if (bar.enabled()) std::fprintf(stderr, "\n");
        log(
            fmt::format("[{}] step {}/{} loss {:.3f} acc {:.3f} mlm {:.3f} progress {:.3f} "
                        "{:.2f} step/s",
                        name, s.step + 1, stage.steps, loss_avg, acc_avg, s.mlm, s.progress, rate));
      }
    };
    trainMarvalStage(policy, lw.worlds, data, stage, c.seed, index, first, hooks);
    bar.finish();
    const double sr = successRate(policy, lw.worlds, val, c.max_actions);
    const std::string line = fmt::format(
        "{}: {} steps, loss {:.3f}, train accuracy {:.3f}, validation SR (teleport, {} "
        "episodes of unseen generated worlds) {:.3f}",
        name, stage.steps, loss_avg, acc_avg, val.size(), sr);
    log(line);
    summary.push_back(line);
    history.push_back({{"stage", name},
                       {"steps", stage.steps},
                       {"loss", loss_avg},
                       {"accuracy", acc_avg},
                       {"val_sr", sr}});
    saveState(index + 1, 0, nullptr);
  };

  runStage(0, "pretrain", c.pretrain, pre);
  runStage(1, "finetune", c.finetune, fine.empty() ? pre : fine);
  for (int it = 0; it < c.dagger_iterations; ++it) {
    const int index = 2 + it;
    if (index < stage0) continue;
    const auto& source = c.dagger_source == "pretrain" || fine.empty() ? pre : fine;
    const fs::path dagger_file = work / "state" / fmt::format("dagger_{}.json", it);
    std::vector<MarvalTrajectory> data;
    if (c.dagger_all_references) data = source;
    nlohmann::json saved;
    if (fs::exists(dagger_file)) {
      std::ifstream in(dagger_file);
      saved = nlohmann::json::parse(in);
    } else {
      torch::NoGradGuard no_grad;
      policy.model->eval();
      std::mt19937_64 rng(combineSeed(c.seed, 0xDA66E5ull + static_cast<std::uint64_t>(it)));
      saved = nlohmann::json::array();
      ProgressBar bar(static_cast<std::size_t>(c.dagger_episodes), "DAgger roll-outs", quiet);
      for (int e = 0; e < c.dagger_episodes; ++e) {
        const std::size_t k = random::uniformIndex(rng, source.size());
        const auto t = rollout(policy, lw.worlds[static_cast<std::size_t>(source[k].world)],
                               source[k], c.max_actions, true, nullptr);
        saved.push_back(trajectoryJson(t, k));
        bar.tick();
      }
      bar.finish();
      std::ofstream(dagger_file) << saved.dump();
    }
    for (const auto& j : saved) {
      const MarvalTrajectory& src = source.at(j.at("source").get<std::size_t>());
      if (!c.dagger_all_references) data.push_back(src);
      MarvalTrajectory t = src;
      t.nodes = j.at("nodes").get<std::vector<int>>();
      t.targets = j.at("targets").get<std::vector<int>>();
      t.progress = j.at("progress").get<std::vector<int>>();
      data.push_back(std::move(t));
    }
    runStage(index, fmt::format("dagger{}", it + 1).c_str(), c.dagger, data);
  }

  policy.info = {{"seed", c.seed},
                 {"settings", fs::path(c.source).filename().string()},
                 {"pretraining_worlds", n_pre},
                 {"pretraining_episodes", pre.size()},
                 {"finetuning_episodes", fine.size()},
                 {"stages", history}};
  marval::saveCheckpoint(c.out, policy);
  log("wrote " + c.out);
  return summary;
}

}  // namespace navbridge::bridge
