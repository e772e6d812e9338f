#pragma once

// Training MARVAL (agent/marval/) as the paper does, at a size two CPU cores manage:
//
//   1. pretraining on synthetic episodes of many generated worlds (`navbridge worldgen`'s
//      houses and instructions): masked language modelling, progress, constrained and
//      unconstrained action prediction, every weight updated;
//   2. fine-tuning by behavioural cloning on the bundled worlds' train episodes, updating only
//      the token embeddings (no masking, no MLM);
//   3. one DAgger iteration: the agent drives itself through training episodes, the DAgger
//      expert (agent/dagger_expert.h) labels every state it visits, and it trains on those
//      labels and the reference paths together (token embeddings only, like fine-tuning).
//
// Observations are the eval's teleport observations (the candidates of bridge::
// observeCandidates, the 36 views of bridge::ViewObserver with the checkpoint's feature
// settings), rendered once per node and edge and cached in the work folder. Steps are
// deterministic for a seed (batches and dropout are drawn from (seed, stage, step)), and the
// run resumes from its last saved state. docs/marval.md describes the settings file.

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "agent/marval/checkpoint.h"
#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/world/world.h"

namespace navbridge::bridge {

/// Generated worlds: `count` houses from seeds first_seed, first_seed + 1, ...
struct MarvalWorlds {
  int count = 0;
  std::uint64_t first_seed = 1000;
  int two_storeys_every = 4;  ///< every n-th world has two storeys (0: none)
  int min_rooms = 5, max_rooms = 12;
  int r2r = 60, rxr = 30;
};

struct MarvalStage {
  int steps = 0;
  int episodes_per_batch = 8;
  int max_samples_per_batch = 96;
  double lr = 5e-4;
  int warmup = 100;
  double weight_decay = 0.01;
  double mlm_probability = 0.0;  ///< 0: no MLM
  bool embeddings_only = false;
  /// Learning-rate multiplier, without weight decay, for the lookup tables: the embeddings
  /// (token, direction, type, CLS) and the attention-bias tables. They start at N(0, 1) and at
  /// distances of several units, where lr steps of 1e-3 barely move them in a short run.
  double table_lr_scale = 1.0;
  /// Batches of instructions of about one length: episodes whose token counts round up to the
  /// same multiple of bucket_tokens share a batch (0: any mix). A batch is padded to its longest
  /// instruction, so mixing 30-token and 96-token instructions costs about a third of a step.
  int bucket_tokens = 0;
};

struct MarvalTrainConfig {
  std::string source;  ///< the settings file
  std::string name = "marval";
  std::uint64_t seed = 1;
  std::string out;       ///< the checkpoint written at the end
  std::string work_dir;  ///< generated worlds, feature cache, tokenizer, resumable state
  int threads = 2;
  int checkpoint_every = 100;
  int log_every = 50;
  agent::marval::ModelConfig model;
  int vocab_size = 600;
  agent::marval::FeatureSettings features;
  MarvalWorlds pretrain_worlds;
  MarvalStage pretrain;
  std::vector<std::string> finetune_worlds;
  std::vector<std::string> finetune_sets = {"train_r2r", "train_rxr"};
  MarvalStage finetune;
  int dagger_iterations = 1;
  int dagger_episodes = 300;
  /// Where DAgger drives: the fine-tuning episodes ("finetune"), or the pretraining ones
  /// ("pretrain", many more worlds; with `update: all` a DAgger pass over the pretraining data).
  std::string dagger_source = "finetune";
  /// The reference paths DAgger trains on beside its roll-outs: all of the source's, or only
  /// those of the episodes it rolled out (so the roll-outs are half the data).
  bool dagger_all_references = true;
  MarvalStage dagger;
  MarvalWorlds val_worlds;  ///< generated unseen worlds for the progress reports
  int val_episodes = 100;
  int max_actions = 20;
};

/// Reads a settings file (configs/agents/*.yaml); InputError naming the file and key. Relative
/// paths in it (out, work_dir, finetune worlds) are relative to the current directory.
MarvalTrainConfig loadMarvalTrainConfig(const std::string& path);

/// A world's graph and its cached teleport observations.
struct MarvalWorld {
  std::string name;
  std::shared_ptr<const NavGraph> graph;
  double camera_height_m = 1.25;
  CandidateOrigin candidates = CandidateOrigin::kGraphCamera;
  int feature_size = 0;
  std::vector<std::vector<float>> views;  ///< per node: 36 x F, world-fixed views
  std::vector<std::vector<float>> edges;  ///< per node: degree x F, the views to its neighbours
};

/// Renders (or reads from `cache_file`, when it exists and matches) the views of every node
/// and edge of `world` (loaded with its mesh).
MarvalWorld marvalWorldFeatures(const World& world, const agent::marval::FeatureSettings& fs,
                                const std::string& cache_file = "");

/// What the runner's teleport mode would show an agent at `node` facing `heading_rad`.
agent::Observation marvalObservation(const MarvalWorld& w, int node, double heading_rad, int step);

/// A walk through a world with a label at each of its nodes.
struct MarvalTrajectory {
  int world = 0;
  std::shared_ptr<const std::vector<int>> tokens;
  std::vector<std::string> reference;  ///< the episode's path (for DAgger and success)
  std::vector<int> nodes;              ///< visited, start first
  double start_heading_rad = 0.0;
  std::vector<int> targets;   ///< per node: candidate index, or the candidate count for STOP
  std::vector<int> progress;  ///< per node: progress class
};

/// The reference path of `episode` as a trajectory (targets: the next node, STOP at the goal;
/// progress: steps done / steps, in `classes` classes).
MarvalTrajectory referenceTrajectory(const MarvalWorld& w, int world_index, const Episode& episode,
                                     const agent::marval::Tokenizer& tokenizer,
                                     const agent::marval::ModelConfig& config);

/// The samples of every step of `t` (their history panoramas shared).
std::vector<agent::marval::StepSample> trajectorySamples(const MarvalWorld& w,
                                                         const MarvalTrajectory& t);

/// Runs `policy` greedily in teleport mode from the start of `t` for at most `max_actions`
/// moves. With `label_expert`, the result's targets are the DAgger expert's actions at each
/// visited node (for aggregation); otherwise they are -1. `success` (may be null) gets whether
/// it stopped within 3 m (shortest-path distance) of the goal.
MarvalTrajectory rollout(agent::marval::Policy& policy, const MarvalWorld& w,
                         const MarvalTrajectory& t, int max_actions, bool label_expert,
                         bool* success);

struct MarvalStepStats {
  int step = 0;
  double loss = 0.0, accuracy = 0.0, mlm = 0.0, progress = 0.0;
};

struct MarvalStageHooks {
  std::function<void(const MarvalStepStats&)> on_step;  ///< after every step
  int checkpoint_every = 0;                             ///< 0: never call save
  /// Saves the run's state; `next_step` is the step to resume at.
  std::function<void(int next_step, torch::optim::Optimizer& optimizer)> save;
  std::string optimizer_file;  ///< the optimizer state to resume from (first_step > 0)
};

/// Draws the episodes of a batch. With bucket_tokens > 0 the instructions of a batch have about
/// one length: the first episode is drawn from all of them, the others from its bucket (token
/// counts rounding up to the same multiple of bucket_tokens), so each episode is drawn equally
/// often and a batch is padded to little more than its own length.
class MarvalBatchSampler {
 public:
  MarvalBatchSampler(const std::vector<MarvalTrajectory>& trajectories, int bucket_tokens);
  /// `episodes` indices into the trajectories (with repeats); none when there are none.
  std::vector<std::size_t> draw(int episodes, std::mt19937_64& rng) const;

 private:
  std::vector<std::size_t> bucket_of_;             // per trajectory
  std::vector<std::vector<std::size_t>> buckets_;  // trajectories per bucket
};

/// Trains `policy` on `trajectories` for steps [first_step, stage.steps) of stage
/// `stage_index` (stage.embeddings_only: only the token embeddings change).
void trainMarvalStage(agent::marval::Policy& policy, const std::vector<MarvalWorld>& worlds,
                      const std::vector<MarvalTrajectory>& trajectories, const MarvalStage& stage,
                      std::uint64_t seed, int stage_index, int first_step,
                      const MarvalStageHooks& hooks = {});

struct MarvalTrainOptions {
  bool quiet = false;
};

/// The whole recipe: worlds, cache, tokenizer, the three stages (resuming a run whose state is
/// in work_dir), then the checkpoint `out`. Returns a one-line summary per stage.
std::vector<std::string> trainMarval(const MarvalTrainConfig& config,
                                     const MarvalTrainOptions& options);

}  // namespace navbridge::bridge
