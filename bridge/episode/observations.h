#pragma once

// View observations: the 36 panorama views at the body's true camera pose and the view towards
// each candidate, rendered (sim/render/render.h) and encoded by a feature extractor into
// agent::Observation::views and agent::Candidate::feature. docs/rendering.md has the feature
// layout.
//
// Thread safety: an ObservationRendering (settings, scenes and their one OpenGL copy each,
// sim::RenderScene) is shared by all threads and thread-safe; each thread makes its own
// ViewObserver (an OSMesa context drawing the shared copy, and an extractor), which is not
// thread-safe.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "agent/agent.h"
#include "sim/render/render.h"
#include "sim/scene.h"

namespace navbridge::bridge {

/// Encodes one rendered view into a fixed-size feature vector.
class FeatureExtractor {
 public:
  virtual ~FeatureExtractor() = default;
  /// "builtin", "semantic" or "onnx:PATH".
  virtual std::string name() const = 0;
  /// Floats per view.
  virtual int size() const = 0;
  /// The render channels encode() reads (sim::RenderChannel bits).
  virtual unsigned channels() const = 0;
  /// Writes size() floats for `view` to `out`.
  virtual void encode(const sim::ViewImage& view, float* out) = 0;
  /// Called once with the scene the views come from, before any encode().
  virtual void bindScene(const sim::Scene& /*scene*/) {}
};

/// The built-in descriptor: 128 floats, deterministic, no weights (layout in docs/rendering.md):
/// [0, 64) colour histogram (4 levels a channel, fractions of pixels), [64, 96) object-id
/// histogram (nothing, structure, then object id mod 30), [96, 128) depth statistics.
constexpr int kBuiltinFeatureSize = 128;

/// "semantic": the built-in layout with floats 66-95 binned by object class, not object id: 66 +
/// semanticClassBin(class), the class being the name of the object's material up to its first
/// '/' (worldgen's materials are "<label>/<colour>"). Bins 0-25 are the 26 classes of the
/// generated worlds, 26-29 any other class (hashed); they mean the same in every world.
int semanticClassBin(const std::string& label);

/// Makes an extractor from its spec: "builtin", "semantic", or "onnx:PATH" (an ONNX image encoder
/// run by OpenCV's DNN module on the RGB view, resized to the model's input of `onnx_input_px`
/// squared, scaled to [0, 1] and normalised with the ImageNet mean and standard deviation, NCHW;
/// the output is flattened). Throws InputError naming `source` for an unknown spec and naming the
/// model file when it cannot be loaded or run.
std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const std::string& spec,
                                                       const std::string& source = "--features",
                                                       int onnx_input_px = 224);

/// The built-in descriptor of one view (the function behind "builtin"); `out` has
/// kBuiltinFeatureSize floats. The view needs RGB, depth and object ids. With `object_bin`
/// (object id -> 0..29, -1 for none), objects are binned by it ("semantic") instead of id mod 30.
void builtinDescriptor(const sim::ViewImage& view, float* out,
                       const std::vector<int>* object_bin = nullptr);

struct ObservationConfig {
  sim::RenderConfig render;
  std::string features = "builtin";  ///< builtin | semantic | onnx:PATH
};

/// Renders and encodes the views of one scene. One per thread.
class ViewObserver {
 public:
  ViewObserver(const sim::Scene& scene, const ObservationConfig& config);
  /// Draws `gl_scene` (the OpenGL copy of `scene`, shared with other threads' observers; made
  /// with config.render.textures) instead of uploading a copy of its own. `scene` must outlive
  /// the observer's constructor only.
  ViewObserver(std::shared_ptr<const sim::RenderScene> gl_scene, const sim::Scene& scene,
               const ObservationConfig& config);
  ~ViewObserver();
  ViewObserver(const ViewObserver&) = delete;
  ViewObserver& operator=(const ViewObserver&) = delete;

  /// Fills obs.views (the 36 views at optical centre `p_WC`, world-fixed as in Matterport3D:
  /// view step 0 faces heading 0) with their directions, relative to (obs.heading_rad,
  /// obs.elevation_rad), and features; and each obs.candidates[k].feature with the features of
  /// the view towards the candidate (at its heading_rad and elevation_rad, which must be set).
  void observe(const Eigen::Vector3d& p_WC, agent::Observation& obs);

  const FeatureExtractor& extractor() const { return *extractor_; }
  sim::Renderer& renderer() { return *renderer_; }
  /// The panorama of the last observe().
  const sim::Panorama& panorama() const { return panorama_; }

 private:
  ObservationConfig config_;
  std::unique_ptr<sim::Renderer> renderer_;
  std::unique_ptr<FeatureExtractor> extractor_;
  sim::Panorama panorama_;
  sim::ViewImage candidate_view_;
};

/// Fills the direction fields of `view` (index, angles and bins) for an agent at heading
/// `agent_heading_rad` and camera elevation `agent_elevation_rad`.
void setViewDirection(int view_index, double agent_heading_rad, double agent_elevation_rad,
                      agent::View& view);

/// The settings and scenes views are rendered from, by scan. Shared by all threads; makes one
/// ViewObserver per thread and scan, all of a scan drawing one sim::RenderScene, uploaded by the
/// first makeObserver for it and kept for the object's lifetime.
class ObservationRendering {
 public:
  /// Checks the feature spec (loading an ONNX model once); InputError for bad settings.
  explicit ObservationRendering(ObservationConfig config);
  void addScene(const std::string& scan, std::shared_ptr<const sim::Scene> scene);
  /// A new observer for `scan`; InputError when no scene was added for it. Thread-safe.
  std::unique_ptr<ViewObserver> makeObserver(const std::string& scan) const;
  /// The OpenGL copy of `scan`'s scene the observers share (uploaded on first use);
  /// InputError when no scene was added for it. Thread-safe.
  std::shared_ptr<const sim::RenderScene> renderScene(const std::string& scan) const;
  const ObservationConfig& config() const { return config_; }
  int featureSize() const { return feature_size_; }

 private:
  ObservationConfig config_;
  int feature_size_ = 0;
  std::map<std::string, std::shared_ptr<const sim::Scene>> scenes_;
  // Uploaded copies by scan, made under gl_mutex_ (one upload per scan and process).
  mutable std::mutex gl_mutex_;
  mutable std::map<std::string, std::shared_ptr<const sim::RenderScene>> gl_scenes_;
};

/// Where a run's observations come from (`--observations`, docs/eval.md "Observations"):
///   none      no views, no features (candidates and feedback only);
///   rendered  the 36 views and the candidates' views rendered at the body's TRUE camera pose
///             and encoded by the feature extractor (ObservationRendering);
///   lookup    pre-computed features read from a feature file (FeatureLookup), by the node the
///             body is LOCALISED on, as graph agents are fed in continuous worlds.
enum class ObservationSource { kNone, kRendered, kLookup };

/// "none", "rendered" or "lookup".
const char* observationSourceName(ObservationSource source);
/// Parses the names above; InputError naming `option` otherwise.
ObservationSource parseObservationSource(const std::string& text, const std::string& option);

/// The 36-view features of every node of a feature file (bridge/features/feature_file.h reads
/// it: loadFeatureLookup), for --observations lookup. Shared read-only by every thread.
///
/// observe() fills obs.views with the localised node's 36 rows (view v = row v, world-fixed
/// directions as rendered views: setViewDirection) and each candidate's feature with the row of
/// its direction bin (agent/directions.h: the view of the panorama closest to the candidate's
/// absolute heading and elevation, as Matterport3D's feature-file agents take it).
class FeatureLookup {
 public:
  /// `path` names the file in messages; `size` is D, floats per view.
  FeatureLookup(std::string path, int size);
  /// Adds a node's 36 * size floats (row-major, row = view index). InputError naming the file
  /// and the node for another count or a node given twice.
  void add(const std::string& scan, const std::string& viewpoint, std::vector<float> values);
  /// The node's 36 * size floats, or null when the file has none for it.
  const float* find(const std::string& scan, const std::string& viewpoint) const;
  /// InputError naming the file (and `option`) for the first of `viewpoints` of `scan` it lacks.
  void requireNodes(const std::string& scan, const std::vector<std::string>& viewpoints,
                    const std::string& option = "--feature-file") const;
  /// Fills obs.views and the candidates' features for the node obs.viewpoint_id of `scan`
  /// (whose nodes requireNodes has checked); the directions relative to obs.heading_rad and
  /// obs.elevation_rad. Reuses the storage of `obs`.
  void observe(const std::string& scan, agent::Observation& obs) const;

  const std::string& path() const { return path_; }
  int featureSize() const { return size_; }
  std::size_t nodeCount() const { return nodes_.size(); }

 private:
  std::string path_;
  int size_ = 0;
  std::unordered_map<std::string, std::vector<float>> nodes_;  // "<scan>\t<viewpoint>"
};

}  // namespace navbridge::bridge
