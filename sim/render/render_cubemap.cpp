// The cube-map path: six 90-degree faces, each with a one-pixel border so that bilinear lookups
// never cross a face edge, rendered into one atlas; views, panoramas and equirectangular images
// resampled from it with precomputed maps.

#include "sim/render/render.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>
#include <vector>

#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/render/render_internal.h"

namespace navbridge::sim {
namespace {

namespace gl = render_internal::gl;
using render_internal::CubeMaps;
using render_internal::PassCamera;

// The six cube faces, world-aligned: headings 0, 90, 180, 270 deg, then up and down.
Eigen::Matrix3d makeCubeFaceRotation(int face) {
  if (face < 4) return cameraRotation(face * kPi / 2.0, 0.0);
  Eigen::Matrix3d R;
  const Eigen::Vector3d right = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d forward(0.0, 0.0, face == 4 ? 1.0 : -1.0);
  R.col(0) = right;
  R.col(1) = forward.cross(right);
  R.col(2) = forward;
  return R;
}

const Eigen::Matrix3d& cubeFaceRotation(int face) {
  static const std::array<Eigen::Matrix3d, 6> rotations = [] {
    std::array<Eigen::Matrix3d, 6> r;
    for (int f = 0; f < 6; ++f) r[static_cast<std::size_t>(f)] = makeCubeFaceRotation(f);
    return r;
  }();
  return rotations[static_cast<std::size_t>(face)];
}

// Which face a direction in W falls on (the largest component), as cubeFaceRotation numbers it.
int cubeFaceOf(const Eigen::Vector3d& d) {
  const double ax = std::abs(d.x()), ay = std::abs(d.y()), az = std::abs(d.z());
  if (az >= ax && az >= ay) return d.z() > 0.0 ? 4 : 5;
  if (ay >= ax) return d.y() > 0.0 ? 0 : 2;
  return d.x() > 0.0 ? 1 : 3;
}

}  // namespace

void Renderer::Impl::renderCube(const Eigen::Vector3d& p_WC, unsigned channels) {
  PassCamera cam;
  cam.p_WC = p_WC;
  // The face covers 90 degrees over face_px pixels; the border extends it by one pixel a side.
  cam.tan_half_x = cam.tan_half_y = static_cast<double>(face_stride) / face_px;
  cam.lod_error_rad = render_internal::lodErrorRad(cam.tan_half_y, face_stride);
  beginPass(cube_target, channels);
  gl::Enable(GL_SCISSOR_TEST);
  for (int f = 0; f < 6; ++f) {
    // With the flipped projection a viewport's bottom window row holds its image's top row, and
    // glReadPixels returns window rows bottom-up: face f comes back as rows [f * s, (f + 1) * s)
    // of the read-back, top row first.
    const int y0 = f * face_stride;
    gl::Viewport(0, y0, face_stride, face_stride);
    gl::Scissor(0, y0, face_stride, face_stride);
    cam.R_WC = cubeFaceRotation(f);
    drawScene(cam);
  }
  gl::Disable(GL_SCISSOR_TEST);
  if (channels & kRgb) atlas_rgb.create(6 * face_stride, face_stride, CV_8UC3);
  readBack(cube_target, channels, atlas_rgb.data);
  if (channels & kDepth) atlas_range.swap(range_buf);
  if (channels & kObjectId) atlas_object.swap(object_buf);
  atlas_channels = channels;
}

namespace {

// Atlas coordinates (x, y in pixels, centres at integers as cv::remap wants) of direction d, for
// faces of face_px pixels (plus the border).
void atlasCoord(int face_px, const Eigen::Vector3d& d, float& x, float& y) {
  const int face_stride = face_px + 2;
  const int f = cubeFaceOf(d);
  const Eigen::Vector3d c = cubeFaceRotation(f).transpose() * d;
  const double half = 0.5 * face_px;
  const double u = 0.5 * face_stride + half * c.x() / c.z();
  const double v = 0.5 * face_stride + half * c.y() / c.z();
  x = static_cast<float>(u - 0.5);
  y = static_cast<float>(v - 0.5 + f * face_stride);
}

// Builds maps for an image of w x h whose pixel (u, v) looks along ray(u, v).
template <typename Ray>
void buildMaps(int face_px, int w, int h, Ray&& ray, CubeMaps& maps) {
  cv::Mat map_x(h, w, CV_32FC1), map_y(h, w, CV_32FC1);
  maps.nearest.resize(static_cast<std::size_t>(w) * h);
  const int atlas_w = face_px + 2, atlas_h = 6 * (face_px + 2);
  for (int v = 0; v < h; ++v) {
    float* mx = map_x.ptr<float>(v);
    float* my = map_y.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      atlasCoord(face_px, ray(u + 0.5, v + 0.5), mx[u], my[u]);
      const int nx = std::clamp(static_cast<int>(std::lround(mx[u])), 0, atlas_w - 1);
      const int ny = std::clamp(static_cast<int>(std::lround(my[u])), 0, atlas_h - 1);
      maps.nearest[static_cast<std::size_t>(v) * w + u] = ny * atlas_w + nx;
    }
  }
  cv::convertMaps(map_x, map_y, maps.fixed_xy, maps.fixed_a, CV_16SC2);
}

void buildPinholeMaps(const RenderConfig& config, int face_px, double heading_rad,
                      double elevation_rad, CubeMaps& maps) {
  const Eigen::Matrix3d R = cameraRotation(heading_rad, elevation_rad);
  const double f = focalLengthPx(config);
  const double cx = 0.5 * config.width, cy = 0.5 * config.height;
  buildMaps(
      face_px, config.width, config.height,
      [&](double u, double v) {
        return Eigen::Vector3d(R * Eigen::Vector3d((u - cx) / f, (v - cy) / f, 1.0));
      },
      maps);
}

}  // namespace

std::shared_ptr<const std::vector<CubeMaps>> render_internal::panoramaMaps(
    const RenderConfig& config, int face_px, double base_heading_rad) {
  using Key = std::tuple<int, int, double, int, double>;
  // A handful of configurations a process at most; the oldest go past kMaxEntries (renderers
  // holding them keep theirs).
  constexpr std::size_t kMaxEntries = 16;
  static std::mutex mutex;
  static std::map<Key, std::shared_ptr<const std::vector<CubeMaps>>> cache;
  static std::deque<Key> order;
  const Key key{config.width, config.height, config.vfov_deg, face_px, base_heading_rad};
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  auto maps = std::make_shared<std::vector<CubeMaps>>(kPanoramaViews);
  for (int k = 0; k < kPanoramaViews; ++k) {
    buildPinholeMaps(config, face_px, panoramaViewHeading(k, base_heading_rad),
                     panoramaViewElevation(k), (*maps)[static_cast<std::size_t>(k)]);
  }
  if (order.size() >= kMaxEntries) {
    cache.erase(order.front());
    order.pop_front();
  }
  order.push_back(key);
  cache.emplace(key, maps);
  return maps;
}

void Renderer::Impl::buildViewMaps(double heading_rad, double elevation_rad, CubeMaps& maps) {
  buildPinholeMaps(config, face_px, heading_rad, elevation_rad, maps);
}

void Renderer::Impl::resample(const CubeMaps& maps, int w, int h, unsigned channels,
                              const float* zf, ViewImage& out) {
  NAVBRIDGE_CHECK((channels & ~atlas_channels) == 0,
                  "resampling channels the cube map was not rendered with");
  sizeView(out, w, h, channels);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  if (channels & kRgb) {
    cv::Mat dst(h, w, CV_8UC3, out.rgb.data());
    cv::remap(atlas_rgb, dst, maps.fixed_xy, maps.fixed_a, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  }
  if (channels & kDepth) {
    for (std::size_t i = 0; i < n; ++i) {
      const float r = atlas_range[static_cast<std::size_t>(maps.nearest[i])];
      out.depth_m[i] = zf ? r * zf[i] : r;
    }
  }
  if (channels & kObjectId) {
    for (std::size_t i = 0; i < n; ++i) {
      out.object_id[i] = atlas_object[static_cast<std::size_t>(maps.nearest[i])];
    }
  }
}

void Renderer::renderPanorama(const Eigen::Vector3d& p_WC, double base_heading_rad,
                              unsigned channels, Panorama& out) {
  renderPanorama(p_WC, base_heading_rad, channels, impl_->config.panorama, out);
}

void Renderer::renderPanorama(const Eigen::Vector3d& p_WC, double base_heading_rad,
                              unsigned channels, PanoramaMethod method, Panorama& out) {
  Impl& m = *impl_;
  m.makeCurrent();
  out.base_heading_rad = base_heading_rad;
  out.views.resize(kPanoramaViews);
  if (method == PanoramaMethod::kPerView) {
    for (int k = 0; k < kPanoramaViews; ++k) {
      CameraPose pose{p_WC, panoramaViewHeading(k, base_heading_rad), panoramaViewElevation(k)};
      m.renderPinhole(pose, channels, out.views[static_cast<std::size_t>(k)]);
    }
    return;
  }
  m.renderCube(p_WC, channels);
  if (!m.view_maps || !(m.view_maps_base == base_heading_rad)) {
    m.view_maps = render_internal::panoramaMaps(m.config, m.face_px, base_heading_rad);
    m.view_maps_base = base_heading_rad;
  }
  for (int k = 0; k < kPanoramaViews; ++k) {
    m.resample((*m.view_maps)[static_cast<std::size_t>(k)], m.config.width, m.config.height,
               channels, m.zfactor.data(), out.views[static_cast<std::size_t>(k)]);
  }
}

void Renderer::renderCubeMap(const Eigen::Vector3d& p_WC, unsigned channels) {
  impl_->makeCurrent();
  impl_->renderCube(p_WC, channels);
}

void Renderer::viewFromCubeMap(double heading_rad, double elevation_rad, unsigned channels,
                               ViewImage& out) {
  Impl& m = *impl_;
  m.buildViewMaps(heading_rad, elevation_rad, m.scratch_maps);
  m.resample(m.scratch_maps, m.config.width, m.config.height, channels, m.zfactor.data(), out);
}

void Renderer::renderEquirect(const Eigen::Vector3d& p_WC, double base_heading_rad,
                              unsigned channels, ViewImage& out) {
  Impl& m = *impl_;
  m.makeCurrent();
  m.renderCube(p_WC, channels);
  const int w = m.config.equirect_width, h = w / 2;
  if (m.equirect_maps.nearest.empty() || !(m.equirect_base == base_heading_rad)) {
    buildMaps(
        m.face_px, w, h,
        [&](double u, double v) {
          const double heading = base_heading_rad - kPi + u * kTwoPi / w;
          const double elevation = kPi / 2.0 - v * kPi / h;
          return Eigen::Vector3d(std::sin(heading) * std::cos(elevation),
                                 std::cos(heading) * std::cos(elevation), std::sin(elevation));
        },
        m.equirect_maps);
    m.equirect_base = base_heading_rad;
  }
  m.resample(m.equirect_maps, w, h, channels, nullptr, out);
}

}  // namespace navbridge::sim
