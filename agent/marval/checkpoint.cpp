#include "agent/marval/checkpoint.h"

#include <cstdio>
#include <filesystem>
#include <numeric>

#include "sim/core/error.h"

namespace navbridge::agent::marval {
namespace {

torch::Tensor bytesTensor(const std::string& s) {
  auto t = torch::empty({static_cast<std::int64_t>(s.size())}, torch::kUInt8);
  std::copy(s.begin(), s.end(), t.data_ptr<std::uint8_t>());
  return t;
}

std::string tensorBytes(const torch::Tensor& t) {
  const auto c = t.contiguous().to(torch::kUInt8);
  const auto* p = c.data_ptr<std::uint8_t>();
  return std::string(p, p + c.numel());
}

int intField(const nlohmann::json& j, const char* key, int def, int lo, const std::string& src) {
  if (!j.contains(key)) return def;
  if (!j[key].is_number_integer() || j[key].get<long long>() < lo) {
    throw InputError(src, key, "expected an integer >= " + std::to_string(lo));
  }
  return j[key].get<int>();
}

}  // namespace

nlohmann::json modelConfigJson(const ModelConfig& c) {
  return {{"d_model", c.d_model},
          {"layers", c.layers},
          {"heads", c.heads},
          {"ff", c.ff},
          {"history_layers", c.history_layers},
          {"dropout", c.dropout},
          {"feature_size", c.feature_size},
          {"vocab_size", c.vocab_size},
          {"max_text_tokens", c.max_text_tokens},
          {"max_history", c.max_history},
          {"progress_classes", c.progress_classes},
          {"rel_buckets", c.rel_buckets},
          {"rel_max_distance", c.rel_max_distance}};
}

ModelConfig modelConfigFromJson(const nlohmann::json& j, const std::string& source) {
  ModelConfig c;
  if (!j.is_object()) throw InputError(source, "model", "expected an object");
  c.d_model = intField(j, "d_model", c.d_model, 1, source);
  c.layers = intField(j, "layers", c.layers, 1, source);
  c.heads = intField(j, "heads", c.heads, 1, source);
  c.ff = intField(j, "ff", c.ff, 1, source);
  c.history_layers = intField(j, "history_layers", c.history_layers, 1, source);
  c.feature_size = intField(j, "feature_size", c.feature_size, 1, source);
  c.vocab_size = intField(j, "vocab_size", c.vocab_size, 0, source);
  c.max_text_tokens = intField(j, "max_text_tokens", c.max_text_tokens, 2, source);
  c.max_history = intField(j, "max_history", c.max_history, 0, source);
  c.progress_classes = intField(j, "progress_classes", c.progress_classes, 1, source);
  c.rel_buckets = intField(j, "rel_buckets", c.rel_buckets, 4, source);
  c.rel_max_distance = intField(j, "rel_max_distance", c.rel_max_distance, 2, source);
  if (j.contains("dropout")) {
    if (!j["dropout"].is_number() || j["dropout"].get<double>() < 0.0 ||
        j["dropout"].get<double>() >= 1.0) {
      throw InputError(source, "dropout", "expected a number in [0, 1)");
    }
    c.dropout = j["dropout"].get<double>();
  }
  return c;
}

void saveCheckpoint(const std::string& path, const Policy& policy) {
  torch::serialize::OutputArchive archive;
  policy.model->save(archive);
  const nlohmann::json meta = {{"format", "navbridge-marval-1"},
                               {"name", policy.name},
                               {"model", modelConfigJson(policy.config)},
                               {"features",
                                {{"extractor", policy.features.extractor},
                                 {"width", policy.features.width},
                                 {"height", policy.features.height},
                                 {"vfov_deg", policy.features.vfov_deg},
                                 {"camera_height_m", policy.features.camera_height_m},
                                 {"candidates", policy.features.candidates}}},
                               {"info", policy.info}};
  archive.write("navbridge_meta", bytesTensor(meta.dump()));
  archive.write("navbridge_tokenizer", bytesTensor(policy.tokenizer.serialized()));
  const std::string tmp = path + ".tmp";
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  archive.save_to(tmp);
  std::filesystem::rename(tmp, path);
}

Policy loadCheckpoint(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(path, "", "MARVAL checkpoint not found");
  }
  torch::serialize::InputArchive archive;
  torch::Tensor meta_t, tok_t;
  try {
    archive.load_from(path);
    archive.read("navbridge_meta", meta_t);
    archive.read("navbridge_tokenizer", tok_t);
  } catch (const c10::Error& e) {
    throw InputError(path, "", "not a MARVAL checkpoint (navbridge train writes them)");
  }
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(tensorBytes(meta_t));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "navbridge_meta", std::string("bad JSON: ") + e.what());
  }
  if (meta.value("format", "") != "navbridge-marval-1") {
    throw InputError(path, "format", "expected navbridge-marval-1");
  }
  Policy p{meta.value("name", "marval"),
           modelConfigFromJson(meta.value("model", nlohmann::json::object()), path),
           {},
           Tokenizer::fromSerialized(tensorBytes(tok_t), path),
           nullptr,
           meta.value("info", nlohmann::json::object())};
  const auto f = meta.value("features", nlohmann::json::object());
  p.features.extractor = f.value("extractor", p.features.extractor);
  p.features.width = f.value("width", p.features.width);
  p.features.height = f.value("height", p.features.height);
  p.features.vfov_deg = f.value("vfov_deg", p.features.vfov_deg);
  p.features.camera_height_m = f.value("camera_height_m", p.features.camera_height_m);
  // Written since the candidate rule became a setting; before, candidates were measured from
  // the body's camera.
  p.features.candidates = f.value("candidates", std::string("body-camera"));
  if (p.config.vocab_size != p.tokenizer.vocabSize()) {
    throw InputError(path, "model.vocab_size", "does not match the tokenizer's vocabulary");
  }
  p.model = MarvalModel(p.config);
  try {
    p.model->load(archive);
  } catch (const c10::Error& e) {
    throw InputError(path, "", "the parameters do not fit the model settings in the file");
  }
  p.model->eval();
  return p;
}

std::shared_ptr<const Policy> loadPolicy(const std::string& path) {
  return std::make_shared<const Policy>(loadCheckpoint(path));
}

const FeatureSettings& policyFeatures(const Policy& policy) { return policy.features; }

std::string policyDescription(const Policy& policy) {
  std::int64_t n = 0;
  for (const auto& t : policy.model->parameters()) n += t.numel();
  return policy.name + " (" + std::to_string(n) + " parameters, " +
         std::to_string(policy.config.layers) + " layers, width " +
         std::to_string(policy.config.d_model) + ")";
}

}  // namespace navbridge::agent::marval
