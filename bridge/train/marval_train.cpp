#include "bridge/train/marval_train.h"

#include <fmt/format.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "agent/dagger_expert.h"
#include "agent/marval/marval_agent.h"
#include "agent/marval/threads.h"
#include "bridge/authoring/worldgen/worldgen.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/runner.h"
#include "bridge/run/nav_graph_view.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/progress.h"
#include "sim/core/rng.h"
#include "sim/core/yaml_config.h"

namespace navbridge::bridge {
namespace fs = std::filesystem;
namespace marval = agent::marval;

namespace {

constexpr double kSuccessRadiusM = 3.0;

// ---- settings file ----------------------------------------------------------------------

class Keys {
 public:
  Keys(const YAML::Node& node, std::string path, std::string prefix)
      : node_(node), path_(std::move(path)), prefix_(std::move(prefix)) {
    if (present(node_) && !node_.IsMap()) throw InputError(path_, prefix_, "expected a mapping");
  }
  ~Keys() = default;
  Keys(const Keys&) = delete;
  Keys& operator=(const Keys&) = delete;

  /// Throws for keys not read.
  void finish() const {
    if (!present(node_)) return;
    for (const yaml::Entry& e : yaml::entries(node_, path_, prefix_)) {
      if (!seen_.count(e.key)) throw InputError(path_, e.field, "unknown key");
    }
  }
  YAML::Node get(const std::string& k) {
    seen_.insert(k);
    return present(node_) ? node_[k] : YAML::Node();
  }
  /// Whether a node holds a value (a missing key or `~` does not).
  static bool present(const YAML::Node& n) { return n.IsDefined() && !n.IsNull(); }
  std::string key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }

  void number(const std::string& k, double& v, double lo, double hi = 1e300) {
    const YAML::Node n = get(k);
    if (!present(n)) return;
    v = yaml::number(n, path_, key(k), lo, hi);
  }
  void integer(const std::string& k, int& v, int lo, int hi = 1 << 30) {
    const YAML::Node n = get(k);
    if (!present(n)) return;
    v = static_cast<int>(yaml::integer(n, path_, key(k), lo, hi));
  }
  void seed(const std::string& k, std::uint64_t& v) {
    const YAML::Node n = get(k);
    if (!present(n)) return;
    v = static_cast<std::uint64_t>(yaml::integer(n, path_, key(k), 0, 1000000000000000));
  }
  void text(const std::string& k, std::string& v) {
    const YAML::Node n = get(k);
    if (!present(n)) return;
    v = yaml::string(n, path_, key(k));
  }
  void texts(const std::string& k, std::vector<std::string>& v) {
    const YAML::Node n = get(k);
    if (!present(n)) return;
    v = yaml::strings(n, path_, key(k));
  }
  const std::string& path() const { return path_; }

 private:
  YAML::Node node_;
  std::string path_, prefix_;
  std::set<std::string> seen_;
};

void readWorlds(Keys& parent, const std::string& k, MarvalWorlds& w) {
  Keys keys(parent.get(k), parent.path(), parent.key(k));
  keys.integer("count", w.count, 0, 100000);
  keys.seed("first_seed", w.first_seed);
  keys.integer("two_storeys_every", w.two_storeys_every, 0);
  std::string rooms;
  keys.text("rooms", rooms);
  if (!rooms.empty()) {
    if (std::sscanf(rooms.c_str(), "%d-%d", &w.min_rooms, &w.max_rooms) != 2 || w.min_rooms < 5 ||
        w.max_rooms > 14 || w.min_rooms > w.max_rooms) {
      throw InputError(keys.path(), keys.key("rooms"),
                       "expected MIN-MAX with 5 <= MIN <= MAX <= 14");
    }
  }
  keys.integer("r2r", w.r2r, 0, 50000);
  keys.integer("rxr", w.rxr, 0, 50000);
  keys.finish();
}

void readStage(Keys& keys, MarvalStage& s) {
  keys.integer("steps", s.steps, 0);
  keys.integer("episodes_per_batch", s.episodes_per_batch, 1);
  keys.integer("max_samples_per_batch", s.max_samples_per_batch, 1);
  keys.number("lr", s.lr, 0.0, 1.0);
  keys.integer("warmup", s.warmup, 0);
  keys.number("weight_decay", s.weight_decay, 0.0, 1.0);
  keys.number("mlm_probability", s.mlm_probability, 0.0, 0.9);
  keys.number("table_lr_scale", s.table_lr_scale, 0.0, 1000.0);
  keys.integer("bucket_tokens", s.bucket_tokens, 0, 4096);
  std::string update;
  keys.text("update", update);
  if (!update.empty()) {
    if (update != "all" && update != "embeddings") {
      throw InputError(keys.path(), keys.key("update"), "expected all or embeddings");
    }
    s.embeddings_only = update == "embeddings";
  }
}

// ---- feature cache ----------------------------------------------------------------------

constexpr char kCacheMagic[8] = {'N', 'B', 'M', 'V', 'F', '0', '0', '1'};

bool readCache(const std::string& file, const std::string& key, MarvalWorld& w) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  char magic[8];
  in.read(magic, 8);
  if (!in || !std::equal(magic, magic + 8, kCacheMagic)) return false;
  std::uint32_t key_size = 0;
  in.read(reinterpret_cast<char*>(&key_size), sizeof key_size);
  std::string stored(key_size, '\0');
  in.read(stored.data(), key_size);
  if (!in || stored != key) return false;
  const NavGraph& g = *w.graph;
  w.views.assign(static_cast<std::size_t>(g.size()), {});
  w.edges.assign(static_cast<std::size_t>(g.size()), {});
  const auto f = static_cast<std::size_t>(w.feature_size);
  for (int i = 0; i < g.size(); ++i) {
    auto& v = w.views[static_cast<std::size_t>(i)];
    auto& e = w.edges[static_cast<std::size_t>(i)];
    v.resize(marval::kViews * f);
    e.resize(g.neighbours(i).size() * f);
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
    in.read(reinterpret_cast<char*>(e.data()), static_cast<std::streamsize>(e.size() * 4));
  }
  return static_cast<bool>(in) && in.peek() == std::char_traits<char>::eof();
}

void writeCache(const std::string& file, const std::string& key, const MarvalWorld& w) {
  const std::string tmp = file + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(kCacheMagic, 8);
    const auto key_size = static_cast<std::uint32_t>(key.size());
    out.write(reinterpret_cast<const char*>(&key_size), sizeof key_size);
    out.write(key.data(), key_size);
    for (std::size_t i = 0; i < w.views.size(); ++i) {
      out.write(reinterpret_cast<const char*>(w.views[i].data()),
                static_cast<std::streamsize>(w.views[i].size() * 4));
      out.write(reinterpret_cast<const char*>(w.edges[i].data()),
                static_cast<std::streamsize>(w.edges[i].size() * 4));
    }
    if (!out) throw InputError(file, "", "cannot write the feature cache");
  }
  fs::rename(tmp, file);
}

double moveHeading(const NavGraph& g, int from, int to, double heading) {
  const Eigen::Vector3d d = g.floorPoint(to) - g.floorPoint(from);
  return d.head<2>().norm() > 0.0 ? headingOf(d.x(), d.y()) : heading;
}

int neighbourIndex(const NavGraph& g, int node, int next) {
  const IndexRange nb = g.neighbours(node);
  for (std::size_t k = 0; k < nb.size(); ++k) {
    if (nb[k] == next) return static_cast<int>(k);
  }
  return -1;
}

std::string fnv(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

}  // namespace

MarvalTrainConfig loadMarvalTrainConfig(const std::string& path) {
  const YAML::Node root = yaml::loadMapping(path, "MARVAL training settings");
  MarvalTrainConfig c;
  c.source = path;
  Keys top(root, path, "");
  top.text("name", c.name);
  top.seed("seed", c.seed);
  top.text("out", c.out);
  top.text("work_dir", c.work_dir);
  top.integer("threads", c.threads, 1, 256);
  top.integer("checkpoint_every", c.checkpoint_every, 1);
  top.integer("log_every", c.log_every, 1);
  top.integer("max_actions", c.max_actions, 1, 1000);
  {
    Keys m(top.get("model"), path, "model");
    m.integer("d_model", c.model.d_model, 8, 4096);
    m.integer("layers", c.model.layers, 1, 64);
    m.integer("heads", c.model.heads, 1, 64);
    m.integer("ff", c.model.ff, 8, 65536);
    m.integer("history_layers", c.model.history_layers, 1, 16);
    m.number("dropout", c.model.dropout, 0.0, 0.9);
    m.integer("max_text_tokens", c.model.max_text_tokens, 8, 4096);
    m.integer("max_history", c.model.max_history, 0, 256);
    m.finish();
    if (c.model.d_model % c.model.heads != 0) {
      throw InputError(path, "model.heads", "must divide model.d_model");
    }
  }
  {
    Keys t(top.get("tokenizer"), path, "tokenizer");
    t.integer("vocab_size", c.vocab_size, 16, 1000000);
    t.finish();
  }
  {
    Keys f(top.get("features"), path, "features");
    f.text("extractor", c.features.extractor);
    f.integer("width", c.features.width, 8, 4096);
    f.integer("height", c.features.height, 8, 4096);
    f.number("vfov_deg", c.features.vfov_deg, 1.0, 179.0);
    f.number("camera_height_m", c.features.camera_height_m, 0.05, 5.0);
    f.finish();
    makeFeatureExtractor(c.features.extractor, path + ": features.extractor");
  }
  {
    Keys p(top.get("pretrain"), path, "pretrain");
    readWorlds(p, "worlds", c.pretrain_worlds);
    readStage(p, c.pretrain);
    p.finish();
  }
  c.finetune.embeddings_only = true;
  {
    Keys f(top.get("finetune"), path, "finetune");
    f.texts("worlds", c.finetune_worlds);
    f.texts("episode_sets", c.finetune_sets);
    readStage(f, c.finetune);
    f.finish();
  }
  c.dagger.embeddings_only = true;
  {
    Keys d(top.get("dagger"), path, "dagger");
    d.integer("iterations", c.dagger_iterations, 0, 100);
    d.integer("episodes", c.dagger_episodes, 0);
    d.text("source", c.dagger_source);
    if (c.dagger_source != "finetune" && c.dagger_source != "pretrain") {
      throw InputError(path, "dagger.source", "expected finetune or pretrain");
    }
    std::string refs = "all";
    d.text("references", refs);
    if (refs != "all" && refs != "rolled_out") {
      throw InputError(path, "dagger.references", "expected all or rolled_out");
    }
    c.dagger_all_references = refs == "all";
    readStage(d, c.dagger);
    d.finish();
  }
  {
    Keys v(top.get("validation"), path, "validation");
    readWorlds(v, "worlds", c.val_worlds);
    v.integer("episodes", c.val_episodes, 0);
    v.finish();
  }
  top.finish();
  if (c.out.empty()) throw InputError(path, "out", "required: the checkpoint to write");
  if (c.work_dir.empty()) throw InputError(path, "work_dir", "required");
  c.model.feature_size = kBuiltinFeatureSize;
  return c;
}

MarvalWorld marvalWorldFeatures(const World& world, const marval::FeatureSettings& fs_,
                                const std::string& cache_file) {
  MarvalWorld w;
  w.name = world.name();
  w.graph = world.graph;
  w.camera_height_m = fs_.camera_height_m;
  ObservationConfig oc;
  oc.render.width = fs_.width;
  oc.render.height = fs_.height;
  oc.render.vfov_deg = fs_.vfov_deg;
  oc.features = fs_.extractor;
  w.feature_size = makeFeatureExtractor(oc.features)->size();
  const std::string key = fmt::format(
      "{} {} {}x{} vfov {} cam {} nodes {} edges {}", w.name, fs_.extractor, fs_.width, fs_.height,
      fs_.vfov_deg, fs_.camera_height_m, world.graph->size(), world.graph->edgeCount());
  if (!cache_file.empty() && readCache(cache_file, key, w)) return w;
  if (!world.scene) throw InputError(world.dir, "", "MARVAL's features need the world's mesh");
  ViewObserver observer(*world.scene, oc);
  const NavGraph& g = *w.graph;
  const auto f = static_cast<std::size_t>(w.feature_size);
  w.views.assign(static_cast<std::size_t>(g.size()), {});
  w.edges.assign(static_cast<std::size_t>(g.size()), {});
  agent::Observation obs;
  for (int i = 0; i < g.size(); ++i) {
    if (g.neighbours(i).size() == 0) {
      w.views[static_cast<std::size_t>(i)].assign(marval::kViews * f, 0.0f);
      continue;
    }
    const Eigen::Vector3d camera = g.floorPoint(i) + Eigen::Vector3d(0, 0, w.camera_height_m);
    observeCandidates(g, i, camera, 0.0, 0, obs);
    observer.observe(camera, obs);
    auto& v = w.views[static_cast<std::size_t>(i)];
    for (const auto& view : obs.views) v.insert(v.end(), view.feature.begin(), view.feature.end());
    auto& e = w.edges[static_cast<std::size_t>(i)];
    for (const auto& c : obs.candidates) e.insert(e.end(), c.feature.begin(), c.feature.end());
  }
  if (!cache_file.empty()) writeCache(cache_file, key, w);
  return w;
}

agent::Observation marvalObservation(const MarvalWorld& w, int node, double heading_rad, int step) {
  const NavGraph& g = *w.graph;
  agent::Observation obs;
  const Eigen::Vector3d camera = g.floorPoint(node) + Eigen::Vector3d(0, 0, w.camera_height_m);
  observeCandidates(g, node, camera, heading_rad, step, obs);
  const auto f = static_cast<std::size_t>(w.feature_size);
  const auto& views = w.views[static_cast<std::size_t>(node)];
  const auto& edges = w.edges[static_cast<std::size_t>(node)];
  obs.views.resize(marval::kViews);
  for (std::size_t k = 0; k < obs.views.size(); ++k) {
    setViewDirection(static_cast<int>(k), obs.heading_rad, obs.elevation_rad, obs.views[k]);
    obs.views[k].feature.assign(views.begin() + static_cast<std::ptrdiff_t>(k * f),
                                views.begin() + static_cast<std::ptrdiff_t>((k + 1) * f));
  }
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    obs.candidates[k].feature.assign(edges.begin() + static_cast<std::ptrdiff_t>(k * f),
                                     edges.begin() + static_cast<std::ptrdiff_t>((k + 1) * f));
  }
  return obs;
}

MarvalTrajectory referenceTrajectory(const MarvalWorld& w, int world_index, const Episode& e,
                                     const marval::Tokenizer& tokenizer,
                                     const marval::ModelConfig& config) {
  const NavGraph& g = *w.graph;
  MarvalTrajectory t;
  t.world = world_index;
  t.tokens = std::make_shared<const std::vector<int>>(
      tokenizer.encode(e.instruction, config.max_text_tokens));
  t.reference = e.path;
  t.start_heading_rad = e.heading_rad;
  for (const auto& id : e.path) {
    const auto ix = g.find(id);
    if (!ix) throw InputError(e.source, e.field, "viewpoint " + id + " is not in " + w.name);
    t.nodes.push_back(*ix);
  }
  const std::size_t n = t.nodes.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int k = i + 1 < n ? neighbourIndex(g, t.nodes[i], t.nodes[i + 1])
                            : static_cast<int>(g.neighbours(t.nodes[i]).size());
    if (k < 0) throw InputError(e.source, e.field, "the path has a step that is not an edge");
    t.targets.push_back(k);
    const int classes = config.progress_classes;
    t.progress.push_back(n <= 1 ? classes - 1
                                : std::min(classes - 1, static_cast<int>(classes * i / (n - 1))));
  }
  return t;
}

std::vector<marval::StepSample> trajectorySamples(const MarvalWorld& w, const MarvalTrajectory& t) {
  const NavGraph& g = *w.graph;
  std::vector<marval::StepSample> out;
  std::vector<marval::PastStep> history;
  double heading = t.start_heading_rad;
  for (std::size_t i = 0; i < t.nodes.size(); ++i) {
    const agent::Observation obs = marvalObservation(w, t.nodes[i], heading, static_cast<int>(i));
    marval::StepSample s;
    s.tokens = t.tokens;
    s.history = history;
    s.pano = marval::panoOf(obs, w.feature_size);
    s.candidates = marval::candidatesOf(obs, w.feature_size);
    s.target = i < t.targets.size() ? t.targets[i] : -1;
    s.progress = i < t.progress.size() ? t.progress[i] : -1;
    if (i + 1 < t.nodes.size()) {
      const int taken = neighbourIndex(g, t.nodes[i], t.nodes[i + 1]);
      NAVBRIDGE_CHECK(taken >= 0, "a trajectory step that is not an edge");
      history.push_back(marval::pastStepOf(obs, s.pano, taken));
      heading = moveHeading(g, t.nodes[i], t.nodes[i + 1], heading);
    }
    out.push_back(std::move(s));
  }
  return out;
}

MarvalTrajectory rollout(marval::Policy& policy, const MarvalWorld& w, const MarvalTrajectory& t,
                         int max_actions, bool label_expert, bool* success) {
  const NavGraph& g = *w.graph;
  const NavGraphView view(g);
  std::unique_ptr<agent::DaggerExpert> expert;
  if (label_expert) expert = std::make_unique<agent::DaggerExpert>(view, t.reference);
  MarvalTrajectory out;
  out.world = t.world;
  out.tokens = t.tokens;
  out.reference = t.reference;
  out.start_heading_rad = t.start_heading_rad;
  // A Policy is shared read-only; the agent holds only its own episode state.
  std::shared_ptr<const marval::Policy> shared(&policy, [](const marval::Policy*) {});
  marval::MarvalAgent agent(shared);
  agent.resetTokens(t.tokens);
  int node = t.nodes.front();
  double heading = t.start_heading_rad;
  const int goal = *g.find(t.reference.back());
  const int start = node;
  const double start_distance = std::max(1e-6, g.distance(start, goal));
  for (int step = 0; step <= max_actions; ++step) {
    out.nodes.push_back(node);
    if (expert) {
      const agent::ExpertAction a = expert->nextAction(g.viewpointId(node));
      const int degree = static_cast<int>(g.neighbours(node).size());
      const auto next = a.next.empty() ? std::nullopt : g.find(a.next);
      out.targets.push_back(next ? neighbourIndex(g, node, *next) : degree);
      const double left = std::clamp(g.distance(node, goal) / start_distance, 0.0, 1.0);
      out.progress.push_back(
          std::min(policy.config.progress_classes - 1,
                   static_cast<int>(policy.config.progress_classes * (1.0 - left))));
    } else {
      out.targets.push_back(-1);
      out.progress.push_back(-1);
    }
    if (step == max_actions) break;
    const agent::Observation obs = marvalObservation(w, node, heading, step);
    const agent::Action a = agent.act(obs);
    if (a.stop) break;
    const int next = g.neighbours(node)[static_cast<std::size_t>(a.candidate)];
    heading = moveHeading(g, node, next, heading);
    node = next;
  }
  if (success) *success = g.distance(out.nodes.back(), goal) <= kSuccessRadiusM;
  return out;
}

MarvalBatchSampler::MarvalBatchSampler(const std::vector<MarvalTrajectory>& trajectories,
                                       int bucket_tokens)
    : bucket_of_(trajectories.size(), 0) {
  std::map<std::size_t, std::size_t> index;  // rounded length -> bucket
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    std::size_t key = 0;
    if (bucket_tokens > 0) {
      const std::size_t n = trajectories[i].tokens ? trajectories[i].tokens->size() : 0;
      const auto width = static_cast<std::size_t>(bucket_tokens);
      key = (n + width - 1) / width;
    }
    const auto [it, fresh] = index.emplace(key, buckets_.size());
    if (fresh) buckets_.emplace_back();
    bucket_of_[i] = it->second;
    buckets_[it->second].push_back(i);
  }
}

std::vector<std::size_t> MarvalBatchSampler::draw(int episodes, std::mt19937_64& rng) const {
  std::vector<std::size_t> out;
  if (bucket_of_.empty() || episodes <= 0) return out;
  out.push_back(random::uniformIndex(rng, bucket_of_.size()));
  // With bucket_tokens 0 the one bucket is every trajectory in order: a uniform draw, as before.
  const std::vector<std::size_t>& bucket = buckets_[bucket_of_[out.front()]];
  while (static_cast<int>(out.size()) < episodes)
    out.push_back(bucket[random::uniformIndex(rng, bucket.size())]);
  return out;
}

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
