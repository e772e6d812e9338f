#include "bridge/episode/observations.h"

#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "agent/directions.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"

namespace navbridge::bridge {
namespace {

class BuiltinFeatures : public FeatureExtractor {
 public:
  std::string name() const override { return "builtin"; }
  int size() const override { return kBuiltinFeatureSize; }
  unsigned channels() const override { return sim::kAllChannels; }
  void encode(const sim::ViewImage& view, float* out) override { builtinDescriptor(view, out); }
};

// The built-in descriptor with floats 66-95 binned by object class instead of object id: the
// class is the scene material's name up to its first '/' (worldgen names materials
// "<label>/<colour>", docs/worldgen.md), binned by semanticClassBin().
class SemanticFeatures : public FeatureExtractor {
 public:
  std::string name() const override { return "semantic"; }
  int size() const override { return kBuiltinFeatureSize; }
  unsigned channels() const override { return sim::kAllChannels; }
  void bindScene(const sim::Scene& scene) override {
    object_bin_.clear();
    for (std::size_t t = 0; t < scene.triangle_object.size(); ++t) {
      const int id = scene.triangle_object[t];
      if (id < 0) continue;
      if (static_cast<std::size_t>(id) >= object_bin_.size()) {
        object_bin_.resize(static_cast<std::size_t>(id) + 1, -1);
      }
      int& bin = object_bin_[static_cast<std::size_t>(id)];
      if (bin >= 0) continue;
      const int m = scene.triangle_material[t];
      const std::string& material = m >= 0 && m < static_cast<int>(scene.materials.size())
                                        ? scene.materials[static_cast<std::size_t>(m)].name
                                        : std::string();
      bin = semanticClassBin(material.substr(0, material.find('/')));
    }
  }
  void encode(const sim::ViewImage& view, float* out) override {
    builtinDescriptor(view, out, &object_bin_);
  }

 private:
  std::vector<int> object_bin_;  // object id -> class bin (0..29), -1 unknown
};

class OnnxFeatures : public FeatureExtractor {
 public:
  OnnxFeatures(const std::string& path, int input_px) : path_(path), input_px_(input_px) {
    if (!std::filesystem::is_regular_file(path)) {
      throw InputError(path, "", "ONNX model not found");
    }
    try {
      net_ = cv::dnn::readNetFromONNX(path);
    } catch (const cv::Exception& e) {
      throw InputError(path, "", std::string("cannot load the ONNX model: ") + e.what());
    }
    if (net_.empty()) throw InputError(path, "", "cannot load the ONNX model (empty network)");
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    const int dims[4] = {1, 3, input_px_, input_px_};
    blob_.create(4, dims, CV_32F);
    blob_.setTo(0.0f);
    size_ = static_cast<int>(run().total());
    if (size_ <= 0) throw InputError(path, "", "the ONNX model gives an empty output");
  }
  std::string name() const override { return "onnx:" + path_; }
  int size() const override { return size_; }
  unsigned channels() const override { return sim::kRgb; }

  void encode(const sim::ViewImage& view, float* out) override {
    const cv::Mat rgb(view.height, view.width, CV_8UC3, const_cast<std::uint8_t*>(view.rgb.data()));
    if (view.width == input_px_ && view.height == input_px_) {
      resized_ = rgb;
    } else {
      cv::resize(rgb, resized_, cv::Size(input_px_, input_px_), 0, 0, cv::INTER_AREA);
    }
    // ImageNet normalisation, NCHW.
    static constexpr float kMean[3] = {0.485f, 0.456f, 0.406f};
    static constexpr float kStd[3] = {0.229f, 0.224f, 0.225f};
    const std::size_t plane = static_cast<std::size_t>(input_px_) * input_px_;
    float* dst = blob_.ptr<float>();
    for (int y = 0; y < input_px_; ++y) {
      const std::uint8_t* row = resized_.ptr<std::uint8_t>(y);
      for (int x = 0; x < input_px_; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * input_px_ + x;
        for (int c = 0; c < 3; ++c) {
          dst[c * plane + i] = (row[3 * x + c] / 255.0f - kMean[c]) / kStd[c];
        }
      }
    }
    const cv::Mat result = run();
    NAVBRIDGE_CHECK(static_cast<int>(result.total()) == size_, "ONNX output size changed");
    const cv::Mat flat = result.isContinuous() ? result : result.clone();
    std::copy_n(flat.ptr<float>(), size_, out);
  }

 private:
  cv::Mat run() {
    try {
      net_.setInput(blob_);
      cv::Mat result = net_.forward();
      if (result.depth() != CV_32F) result.convertTo(result, CV_32F);
      return result;
    } catch (const cv::Exception& e) {
      throw InputError(path_, "",
                       fmt::format("running the ONNX model on a 1x3x{}x{} input failed: {}",
                                   input_px_, input_px_, e.what()));
    }
  }

  std::string path_;
  int input_px_;
  cv::dnn::Net net_;
  cv::Mat blob_;
  cv::Mat resized_;
  int size_ = 0;
};

}  // namespace

int semanticClassBin(const std::string& label) {
  // The object classes of navbridge's generated worlds (bridge/authoring/worldgen/furnisher.cpp)
  // have a bin each; any other class is hashed (FNV-1a, 32 bits) into the last four.
  static const char* const kClasses[] = {
      "armchair",   "bathtub",      "bed",      "bench", "bin",          "bookshelf", "cabinet",
      "chair",      "coffee table", "counter",  "desk",  "dining table", "fridge",    "lamp",
      "nightstand", "office chair", "plant",    "shelf", "sink",         "sofa",      "stove",
      "table",      "toilet",       "tv stand", "tv",    "wardrobe"};
  constexpr int kKnown = static_cast<int>(sizeof(kClasses) / sizeof(kClasses[0]));
  static_assert(kKnown == 26, "26 named classes, 4 hashed bins");
  for (int i = 0; i < kKnown; ++i) {
    if (label == kClasses[i]) return i;
  }
  std::uint32_t h = 2166136261u;
  for (const char c : label) {
    h ^= static_cast<unsigned char>(c);
    h *= 16777619u;
  }
  return kKnown + static_cast<int>(h % 4u);
}

void builtinDescriptor(const sim::ViewImage& view, float* out, const std::vector<int>* object_bin) {
  const std::size_t n = static_cast<std::size_t>(view.width) * view.height;
  NAVBRIDGE_CHECK(
      view.rgb.size() == 3 * n && view.depth_m.size() == n && view.object_id.size() == n,
      "builtinDescriptor needs RGB, depth and object ids");
  std::fill(out, out + kBuiltinFeatureSize, 0.0f);
  const float w = 1.0f / static_cast<float>(n);
  // Colour and object-id histograms.
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = &view.rgb[3 * i];
    out[(p[0] >> 6) * 16 + (p[1] >> 6) * 4 + (p[2] >> 6)] += w;
    const std::int32_t id = view.object_id[i];
    int bin = id == sim::kNoHit ? 0 : (id < 0 ? 1 : 2 + id % 30);
    if (object_bin && id >= 0) {
      const int c = static_cast<std::size_t>(id) < object_bin->size()
                        ? (*object_bin)[static_cast<std::size_t>(id)]
                        : -1;
      bin = c < 0 ? 1 : 2 + c;
    }
    out[64 + bin] += w;
  }
  // Depth: statistics over the pixels that hit geometry, thirds, histogram.
  double sum = 0.0, sum2 = 0.0, lo = 0.0, hi = 0.0;
  std::size_t hits = 0;
  double third_sum[3] = {0.0, 0.0, 0.0};
  std::size_t third_hits[3] = {0, 0, 0};
  for (int v = 0; v < view.height; ++v) {
    for (int u = 0; u < view.width; ++u) {
      const double d = view.depth_m[static_cast<std::size_t>(v) * view.width + u];
      if (!(d > 0.0)) continue;
      if (hits == 0 || d < lo) lo = d;
      if (hits == 0 || d > hi) hi = d;
      ++hits;
      sum += d;
      sum2 += d * d;
      const int t = std::min(2, 3 * u / view.width);
      third_sum[t] += d;
      ++third_hits[t];
      out[104 + std::min(23, static_cast<int>(d / 0.5))] += w;
    }
  }
  if (hits > 0) {
    const double mean = sum / static_cast<double>(hits);
    out[96] = static_cast<float>(mean);
    out[97] = static_cast<float>(
        std::sqrt(std::max(0.0, sum2 / static_cast<double>(hits) - mean * mean)));
    out[98] = static_cast<float>(lo);
    out[99] = static_cast<float>(hi);
  }
  out[100] = static_cast<float>(hits) * w;
  for (int t = 0; t < 3; ++t) {
    out[101 + t] = third_hits[t]
                       ? static_cast<float>(third_sum[t] / static_cast<double>(third_hits[t]))
                       : 0.0f;
  }
}

std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const std::string& spec,
                                                       const std::string& source,
                                                       int onnx_input_px) {
  if (spec == "builtin") return std::make_unique<BuiltinFeatures>();
  if (spec == "semantic") return std::make_unique<SemanticFeatures>();
  if (spec.rfind("onnx:", 0) == 0 && spec.size() > 5) {
    return std::make_unique<OnnxFeatures>(spec.substr(5), onnx_input_px);
  }
  throw InputError(source, "", "expected builtin, semantic or onnx:PATH, got '" + spec + "'");
}

void setViewDirection(int view_index, double agent_heading_rad, double agent_elevation_rad,
                      agent::View& view) {
  view.view_index = view_index;
  view.heading_rad = sim::panoramaViewHeading(view_index, 0.0);
  view.elevation_rad = sim::panoramaViewElevation(view_index);
  view.rel_heading_rad = wrapPi(view.heading_rad - agent_heading_rad);
  view.rel_elevation_rad = view.elevation_rad - agent_elevation_rad;
  view.direction_bin = agent::directionBin(view.heading_rad, view.elevation_rad);
  view.rel_direction_bin = agent::directionBin(view.rel_heading_rad, view.rel_elevation_rad);
}

ViewObserver::ViewObserver(const sim::Scene& scene, const ObservationConfig& config)
    : config_(config),
      renderer_(std::make_unique<sim::Renderer>(scene, config.render)),
      extractor_(makeFeatureExtractor(config.features)) {
  extractor_->bindScene(scene);
}

ViewObserver::ViewObserver(std::shared_ptr<const sim::RenderScene> gl_scene,
                           const sim::Scene& scene, const ObservationConfig& config)
    : config_(config),
      renderer_(std::make_unique<sim::Renderer>(std::move(gl_scene), config.render)),
      extractor_(makeFeatureExtractor(config.features)) {
  extractor_->bindScene(scene);
}

ViewObserver::~ViewObserver() = default;

void ViewObserver::observe(const Eigen::Vector3d& p_WC, agent::Observation& obs) {
  const unsigned channels = extractor_->channels();
  const int size = extractor_->size();
  const bool cube = config_.render.panorama == sim::PanoramaMethod::kCubeMap;
  renderer_->renderPanorama(p_WC, 0.0, channels, panorama_);
  obs.views.resize(sim::kPanoramaViews);
  for (int k = 0; k < sim::kPanoramaViews; ++k) {
    agent::View& v = obs.views[static_cast<std::size_t>(k)];
    setViewDirection(k, obs.heading_rad, obs.elevation_rad, v);
    v.feature.resize(static_cast<std::size_t>(size));
    extractor_->encode(panorama_.views[static_cast<std::size_t>(k)], v.feature.data());
  }
  for (agent::Candidate& c : obs.candidates) {
    if (cube) {
      renderer_->viewFromCubeMap(c.heading_rad, c.elevation_rad, channels, candidate_view_);
    } else {
      renderer_->renderView({p_WC, c.heading_rad, c.elevation_rad}, channels, candidate_view_);
    }
    c.feature.resize(static_cast<std::size_t>(size));
    extractor_->encode(candidate_view_, c.feature.data());
  }
}

ObservationRendering::ObservationRendering(ObservationConfig config) : config_(std::move(config)) {
  sim::validateRenderConfig(config_.render, "render config");
  feature_size_ = makeFeatureExtractor(config_.features)->size();
}

void ObservationRendering::addScene(const std::string& scan,
                                    std::shared_ptr<const sim::Scene> scene) {
  scenes_[scan] = std::move(scene);
}

std::shared_ptr<const sim::RenderScene> ObservationRendering::renderScene(
    const std::string& scan) const {
  auto it = scenes_.find(scan);
  if (it == scenes_.end()) throw InputError("--render", "", "no scene to render for scan " + scan);
  const std::lock_guard<std::mutex> lock(gl_mutex_);
  std::shared_ptr<const sim::RenderScene>& gl = gl_scenes_[scan];
  if (!gl) gl = std::make_shared<const sim::RenderScene>(*it->second, config_.render.textures);
  return gl;
}

std::unique_ptr<ViewObserver> ObservationRendering::makeObserver(const std::string& scan) const {
  std::shared_ptr<const sim::RenderScene> gl = renderScene(scan);
  return std::make_unique<ViewObserver>(std::move(gl), *scenes_.at(scan), config_);
}

const char* observationSourceName(ObservationSource source) {
  switch (source) {
    case ObservationSource::kNone:
      return "none";
    case ObservationSource::kRendered:
      return "rendered";
    case ObservationSource::kLookup:
      return "lookup";
  }
  return "none";
}

ObservationSource parseObservationSource(const std::string& text, const std::string& option) {
  if (text == "none") return ObservationSource::kNone;
  if (text == "rendered") return ObservationSource::kRendered;
  if (text == "lookup") return ObservationSource::kLookup;
  throw InputError(option, "", "expected none, rendered or lookup, got '" + text + "'");
}

namespace {
std::string lookupKey(const std::string& scan, const std::string& viewpoint) {
  return scan + '\t' + viewpoint;
}
}  // namespace

FeatureLookup::FeatureLookup(std::string path, int size) : path_(std::move(path)), size_(size) {
  NAVBRIDGE_CHECK(size_ > 0, "a feature lookup needs a positive feature size");
}

void FeatureLookup::add(const std::string& scan, const std::string& viewpoint,
                        std::vector<float> values) {
  const std::size_t want =
      static_cast<std::size_t>(sim::kPanoramaViews) * static_cast<std::size_t>(size_);
  if (values.size() != want) {
    throw InputError(
        path_, scan + "_" + viewpoint,
        fmt::format("has {} floats, expected 36 x {} = {}", values.size(), size_, want));
  }
  if (!nodes_.emplace(lookupKey(scan, viewpoint), std::move(values)).second) {
    throw InputError(path_, scan + "_" + viewpoint, "node given twice");
  }
}

const float* FeatureLookup::find(const std::string& scan, const std::string& viewpoint) const {
  const auto it = nodes_.find(lookupKey(scan, viewpoint));
  return it == nodes_.end() ? nullptr : it->second.data();
}

void FeatureLookup::requireNodes(const std::string& scan,
                                 const std::vector<std::string>& viewpoints,
                                 const std::string& option) const {
  std::size_t missing = 0;
  const std::string* first = nullptr;
  for (const auto& v : viewpoints) {
    if (find(scan, v)) continue;
    if (!first) first = &v;
    ++missing;
  }
  if (first) {
    throw InputError(option + " " + path_, scan + "_" + *first,
                     fmt::format("no features for this node ({} of the {} nodes of scan {} are "
                                 "missing): --observations lookup needs every node an agent can "
                                 "be localised on",
                                 missing, viewpoints.size(), scan));
  }
}

void FeatureLookup::observe(const std::string& scan, agent::Observation& obs) const {
  const float* rows = find(scan, obs.viewpoint_id);
  NAVBRIDGE_CHECK(rows != nullptr, "feature lookup: node not in the file (requireNodes first)");
  const auto d = static_cast<std::size_t>(size_);
  obs.views.resize(sim::kPanoramaViews);
  for (int k = 0; k < sim::kPanoramaViews; ++k) {
    agent::View& v = obs.views[static_cast<std::size_t>(k)];
    setViewDirection(k, obs.heading_rad, obs.elevation_rad, v);
    const float* row = rows + static_cast<std::size_t>(k) * d;
    v.feature.assign(row, row + d);
  }
  for (agent::Candidate& c : obs.candidates) {
    const float* row = rows + static_cast<std::size_t>(c.direction_bin) * d;
    c.feature.assign(row, row + d);
  }
}

}  // namespace navbridge::bridge
