#pragma once

// Off-screen rendering of a Scene on the CPU (OSMesa): RGB, depth in metres and object ids, for
// single pinhole views, the 36 views of a panorama and equirectangular images (the camera model,
// the view indexing and the two panorama paths: docs/rendering.md).
//
// Camera frame C: x right, y down, z forward. Pixel (u, v): u right, v down, centres at
// half-integers. Poses: position in W, heading as sim/core/angles.h, elevation positive up.
//
// Thread safety: a RenderScene (the scene's buffers and textures in OpenGL, one copy per process)
// is immutable once built and may be shared by any number of threads, each drawing it through
// its own Renderer; a Renderer (an OSMesa context, framebuffers, read-back buffers) is not
// thread-safe: use one per thread. The free functions are pure.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sim/body_spec.h"
#include "sim/scene.h"

namespace navbridge::sim {

/// How a panorama's 36 views are made.
enum class PanoramaMethod {
  kCubeMap,  ///< render a cube map once at the pose, resample each view (OpenCV remap).
  kPerView,  ///< render each view with its own camera.
};

/// "cube_map" or "per_view".
const char* panoramaMethodName(PanoramaMethod method);

/// Renderer settings (configs/render/*.yaml, the same keys; ranges: docs/rendering.md, Settings).
struct RenderConfig {
  int width = 224;         ///< view width, pixels.
  int height = 224;        ///< view height, pixels.
  double vfov_deg = 60.0;  ///< vertical field of view, degrees.
  double near_m = 0.05;    ///< near clip distance.
  double far_m = 100.0;    ///< far clip distance.
  PanoramaMethod panorama = PanoramaMethod::kCubeMap;
  int cube_face_px = 0;         ///< cube face size, pixels; 0: automatic (cubeFacePx).
  int equirect_width = 1024;    ///< equirectangular width, pixels (height = width / 2).
  bool cull_back_faces = true;  ///< skip triangles seen from behind (glTF single-sided).
  bool textures = true;         ///< load the materials' base-colour textures.

  /// The cube face size actually used: cube_face_px, or (when 0) the size whose central pixel
  /// subtends the same angle as a view's central pixel, rounded up to a multiple of 8.
  int cubeFacePx() const;
};

/// Parses a render config from YAML text; InputError naming `source` and the key for malformed
/// YAML, an unknown key, a bad type or a value out of range.
RenderConfig parseRenderConfig(const std::string& yaml_text, const std::string& source);
/// Reads and parses `path`; errors name the file.
RenderConfig loadRenderConfig(const std::string& path);
/// Throws InputError(source, key, ...) for the first out-of-range field.
void validateRenderConfig(const RenderConfig& config, const std::string& source);

/// Where a camera is and where it looks.
struct CameraPose {
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();  ///< optical centre in W, metres.
  double heading_rad = 0.0;                        ///< sim/core/angles.h convention.
  double elevation_rad = 0.0;                      ///< positive up.
};

/// The camera of a body standing at floor point `p_W_floor`: camera_height_m above it.
CameraPose bodyCamera(const Eigen::Vector3d& p_W_floor, double heading_rad, double elevation_rad,
                      const BodySpec& body);

/// The rotation R_WC from the camera frame C (x right, y down, z forward) to W.
Eigen::Matrix3d cameraRotation(double heading_rad, double elevation_rad);

/// Focal length in pixels of a view of `config` (square pixels): (height / 2) / tan(vfov / 2).
double focalLengthPx(const RenderConfig& config);

/// Where `p_W` appears in the view of `config` from `pose`, in pixels (see the header comment);
/// false when the point is behind the camera (z_C <= 0). The pixel may lie outside the image.
bool projectToPixel(const RenderConfig& config, const CameraPose& pose, const Eigen::Vector3d& p_W,
                    Eigen::Vector2d& pixel);

/// The unit ray in W through pixel (u, v) of the view of `config` from `pose`.
Eigen::Vector3d pixelRay(const RenderConfig& config, const CameraPose& pose, double u, double v);

/// Matterport3D's discretised views: viewIndex = 12 * elevation level + heading step, level
/// 0 = -30 deg, 1 = 0 deg, 2 = +30 deg; heading step k faces base_heading + k * 30 deg.
constexpr int kPanoramaViews = 36;
constexpr int kPanoramaHeadings = 12;
/// Heading of view `view_index` (0..35) of a panorama whose step 0 faces `base_heading_rad`,
/// wrapped into [0, 2*pi).
double panoramaViewHeading(int view_index, double base_heading_rad);
/// Elevation of view `view_index`: -30, 0 or +30 degrees, in radians.
double panoramaViewElevation(int view_index);

/// Which images a render produces.
enum RenderChannel : unsigned {
  kRgb = 1u,
  kDepth = 2u,
  kObjectId = 4u,
  kAllChannels = 7u,
};

/// Object id of pixels where no geometry was hit (structure is -1, objects >= 0).
constexpr std::int32_t kNoHit = -2;

/// The images of one view. Row-major, top row first. Channels not asked for are left empty.
struct ViewImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< width * height * 3, RGB, 0 where nothing was hit.
  /// Metres, 0 where nothing was hit. Pinhole views: z-depth along the optical axis
  /// (Matterport3D's convention); equirectangular images: distance from the optical centre.
  std::vector<float> depth_m;
  std::vector<std::int32_t> object_id;  ///< scene object id, -1 structure, kNoHit nothing.
};

/// The 36 views of a panorama, views[viewIndex].
struct Panorama {
  double base_heading_rad = 0.0;
  std::vector<ViewImage> views;
};

/// Counters of a renderer, for diagnostics.
struct RenderStats {
  std::string gl_renderer;  ///< GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  int textures_loaded = 0;
  std::vector<std::string> textures_missing;  ///< texture files that could not be read.
  std::size_t draw_chunks = 0;                ///< culling chunks the scene was split into.
};

/// The OpenGL copy of a scene: vertex and index buffers, textures (with mipmaps), culling chunks
/// and materials, uploaded once into an OSMesa share group. Renderers made from it draw these
/// objects from their own contexts, so a process holds one copy of each scene however many
/// threads render it. Immutable after construction; safe to share between threads (hold it in
/// a std::shared_ptr; it must outlive its renderers, which keep it alive).
class RenderScene {
 public:
  /// Uploads `scene` (copied: it need not outlive this object). With `textures` false the
  /// materials' texture files are not read (RenderConfig::textures). std::runtime_error when
  /// OSMesa cannot create a context. Textures that cannot be read are listed in stats().
  explicit RenderScene(const Scene& scene, bool textures = true);
  ~RenderScene();
  RenderScene(const RenderScene&) = delete;
  RenderScene& operator=(const RenderScene&) = delete;

  /// Whether the base-colour textures were loaded.
  bool textures() const;
  /// GL renderer, textures loaded and missing, culling chunks.
  const RenderStats& stats() const;

  struct Impl;

 private:
  friend class Renderer;
  std::unique_ptr<Impl> impl_;
};

class Renderer {
 public:
  /// Uploads `scene` (copied: the scene need not outlive the renderer) into a new OSMesa
  /// context. Throws InputError naming `source` for a bad config and std::runtime_error when
  /// OSMesa cannot create a context. Textures that cannot be read render in the material's base
  /// colour and are listed in stats().
  Renderer(const Scene& scene, const RenderConfig& config, const std::string& source = "render");
  /// Draws a shared scene (see RenderScene) from a new OSMesa context of its share group: no
  /// copy of the scene is made. `scene` must not be null and config.textures must equal
  /// scene->textures(). Errors as above.
  Renderer(std::shared_ptr<const RenderScene> scene, const RenderConfig& config,
           const std::string& source = "render");
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const RenderConfig& config() const;
  const RenderStats& stats() const;

  /// One pinhole view of config().width x config().height from `pose`.
  void renderView(const CameraPose& pose, unsigned channels, ViewImage& out);

  /// The 36 views at optical centre `p_WC`, view step 0 facing `base_heading_rad`, by
  /// config().panorama. Buffers of `out` are reused when their sizes fit.
  void renderPanorama(const Eigen::Vector3d& p_WC, double base_heading_rad, unsigned channels,
                      Panorama& out);
  /// As renderPanorama with an explicit method.
  void renderPanorama(const Eigen::Vector3d& p_WC, double base_heading_rad, unsigned channels,
                      PanoramaMethod method, Panorama& out);

  /// Views at the given headings and elevations from the cube map last rendered by
  /// renderCubeMap (fast: a resampling each). Only for PanoramaMethod::kCubeMap users.
  void renderCubeMap(const Eigen::Vector3d& p_WC, unsigned channels);
  void viewFromCubeMap(double heading_rad, double elevation_rad, unsigned channels, ViewImage& out);

  /// An equirectangular image (config().equirect_width x width / 2) at `p_WC`: column c faces
  /// heading base_heading_rad - pi + (c + 0.5) * 2 pi / width, row r elevation
  /// pi / 2 - (r + 0.5) * pi / height. Made from the cube map.
  void renderEquirect(const Eigen::Vector3d& p_WC, double base_heading_rad, unsigned channels,
                      ViewImage& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes `view`'s RGB as an 8-bit PNG; std::runtime_error naming the path on failure.
void writeRgbPng(const ViewImage& view, const std::string& path);
/// Writes depth as a 16-bit PNG in Matterport3D's unit (0.25 mm, value / 4000 = metres; 0 = no
/// reading; clamped at 65535).
void writeDepthPng(const ViewImage& view, const std::string& path);
/// Writes object ids as a 16-bit PNG of id + 2 (0 = nothing hit, 1 = structure, k + 2 = object
/// k; clamped at 65535).
void writeObjectIdPng(const ViewImage& view, const std::string& path);
/// Reads an 8-bit RGB PNG written by writeRgbPng (or any colour image) into `view.rgb`.
ViewImage readRgbPng(const std::string& path);

}  // namespace navbridge::sim
