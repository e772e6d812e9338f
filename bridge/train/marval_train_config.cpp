#include "bridge/train/marval_train.h"

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>
#include <vector>

#include "bridge/episode/observations.h"
#include "sim/core/error.h"
#include "sim/core/yaml_config.h"

// The settings file of `navbridge train` (configs/agents/*.yaml; docs/marval.md).

namespace navbridge::bridge {
namespace {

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

}  // namespace navbridge::bridge
