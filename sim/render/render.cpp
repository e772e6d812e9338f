// OSMesa renderer. One draw pass writes three targets of a framebuffer object: colour (RGBA8),
// distance from the optical centre (R32F) and object id (R32I). Pinhole views convert the
// distance to z-depth with a per-pixel factor; the cube-map path renders six 90-degree faces
// (plus a one-pixel border so that bilinear lookups never cross a face edge) into one atlas and
// resamples views from it with precomputed maps.
//
// The scene upload is in render_upload.cpp and the cube-map path in render_cubemap.cpp;
// render_internal.h holds what they share.

#include "sim/render/render.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>

#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/render/render_internal.h"

namespace navbridge::sim {

CameraPose bodyCamera(const Eigen::Vector3d& p_W_floor, double heading_rad, double elevation_rad,
                      const BodySpec& body) {
  CameraPose pose;
  pose.p_WC = p_W_floor + Eigen::Vector3d(0.0, 0.0, body.camera_height_m);
  pose.heading_rad = heading_rad;
  pose.elevation_rad = elevation_rad;
  return pose;
}

Eigen::Matrix3d cameraRotation(double heading_rad, double elevation_rad) {
  const double sh = std::sin(heading_rad), ch = std::cos(heading_rad);
  const double se = std::sin(elevation_rad), ce = std::cos(elevation_rad);
  const Eigen::Vector3d forward(sh * ce, ch * ce, se);
  const Eigen::Vector3d right(ch, -sh, 0.0);
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R;
  R.col(0) = right;
  R.col(1) = down;
  R.col(2) = forward;
  return R;
}

double focalLengthPx(const RenderConfig& config) {
  return 0.5 * config.height / std::tan(0.5 * degToRad(config.vfov_deg));
}

bool projectToPixel(const RenderConfig& config, const CameraPose& pose, const Eigen::Vector3d& p_W,
                    Eigen::Vector2d& pixel) {
  const Eigen::Vector3d p_C =
      cameraRotation(pose.heading_rad, pose.elevation_rad).transpose() * (p_W - pose.p_WC);
  if (p_C.z() <= 0.0) return false;
  const double f = focalLengthPx(config);
  pixel = {0.5 * config.width + f * p_C.x() / p_C.z(), 0.5 * config.height + f * p_C.y() / p_C.z()};
  return true;
}

Eigen::Vector3d pixelRay(const RenderConfig& config, const CameraPose& pose, double u, double v) {
  const double f = focalLengthPx(config);
  const Eigen::Vector3d d_C((u - 0.5 * config.width) / f, (v - 0.5 * config.height) / f, 1.0);
  return (cameraRotation(pose.heading_rad, pose.elevation_rad) * d_C).normalized();
}

double panoramaViewHeading(int view_index, double base_heading_rad) {
  return wrapTwoPi(base_heading_rad + (view_index % kPanoramaHeadings) * degToRad(30.0));
}

double panoramaViewElevation(int view_index) {
  return degToRad(30.0) * (view_index / kPanoramaHeadings - 1);
}

double render_internal::lodErrorRad(double tan_half, int pixels) {
  // A pixel at the image centre spans 2 tan_half / pixels radians, at the edge's midpoint
  // cos^2 of the half angle of that.
  return tan_half / (pixels * (1.0 + tan_half * tan_half));
}

namespace render_internal::gl {

#define NAVBRIDGE_GL_POINTER(name) decltype(&::gl##name) name = nullptr;
NAVBRIDGE_GL_FUNCTIONS(NAVBRIDGE_GL_POINTER)
#undef NAVBRIDGE_GL_POINTER

void load() {
  static std::once_flag once;
  std::call_once(once, [] {
#define NAVBRIDGE_GL_LOAD(name)                                                     \
  name = reinterpret_cast<decltype(&::gl##name)>(OSMesaGetProcAddress("gl" #name)); \
  if (name == nullptr) throw std::runtime_error("OSMesa has no gl" #name);
    NAVBRIDGE_GL_FUNCTIONS(NAVBRIDGE_GL_LOAD)
#undef NAVBRIDGE_GL_LOAD
  });
}

}  // namespace render_internal::gl

namespace {

namespace gl = render_internal::gl;
using render_internal::PassCamera;

const char* kVertexShader = R"(#version 330
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in int a_object;
uniform mat4 u_mvp;
uniform vec3 u_eye;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_rel;
flat out int v_object;
void main() {
  v_normal = a_normal;
  v_uv = a_uv;
  v_rel = a_pos - u_eye;
  v_object = a_object;
  gl_Position = u_mvp * vec4(a_pos, 1.0);
}
)";

// Lambert shading under a fixed light, two-sided (scene normals may face away from the camera on
// surfaces meant to be seen from both sides). Three variants: flat colour, textured, and textured
// with an alpha mask. Only the masked one discards, so the others keep llvmpipe's early depth test.
const char* kFragmentShaderBody = R"(
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_rel;
flat in int v_object;
uniform vec4 u_color;
uniform sampler2D u_texture;
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_range;
layout(location = 2) out int o_object;
void main() {
  vec4 c = u_color;
#if TEXTURED
  vec4 t = texture(u_texture, v_uv);
#if MASKED
  if (t.a < 0.5) discard;
#endif
  c.rgb *= t.rgb;
#endif
  float d = abs(dot(normalize(v_normal), vec3(0.267261, 0.534522, 0.801784)));
  o_color = vec4(c.rgb * (0.45 + 0.55 * d), 1.0);
  o_range = length(v_rel);
  o_object = v_object;
}
)";

// Column-major 4x4 for glUniformMatrix4fv: projection * view, with the image flipped vertically
// so that glReadPixels returns the top row first.
std::array<float, 16> mvpMatrix(const PassCamera& cam, double near_m, double far_m) {
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  // Eye frame of GL: x right, y up, z backwards = diag(1, -1, -1) * C.
  Eigen::Matrix3d C_to_eye = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Matrix3d R_EW = C_to_eye * cam.R_WC.transpose();
  view.topLeftCorner<3, 3>() = R_EW;
  view.topRightCorner<3, 1>() = -R_EW * cam.p_WC;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = 1.0 / cam.tan_half_x;
  proj(1, 1) = -1.0 / cam.tan_half_y;  // flipped: row 0 of the read-back is the top
  proj(2, 2) = -(far_m + near_m) / (far_m - near_m);
  proj(2, 3) = -2.0 * far_m * near_m / (far_m - near_m);
  proj(3, 2) = -1.0;
  const Eigen::Matrix4f m = (proj * view).cast<float>();
  std::array<float, 16> out;
  std::copy(m.data(), m.data() + 16, out.begin());
  return out;
}

void throwGl(const char* what) {
  throw std::runtime_error(std::string("OpenGL (OSMesa) error: ") + what);
}

GLuint compileShader(GLenum type, const char* source) {
  const GLuint s = gl::CreateShader(type);
  gl::ShaderSource(s, 1, &source, nullptr);
  gl::CompileShader(s);
  GLint ok = 0;
  gl::GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    gl::GetShaderInfoLog(s, sizeof(log), nullptr, log);
    throw std::runtime_error(std::string("OSMesa shader compilation failed: ") + log);
  }
  return s;
}

}  // namespace

void Renderer::Impl::makeCurrent() {
  if (!OSMesaMakeCurrent(context, dummy_buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
    throwGl("OSMesaMakeCurrent failed");
  }
}

void Renderer::Impl::createTarget(Target& t, int w, int h) {
  t.width = w;
  t.height = h;
  gl::GenFramebuffers(1, &t.fbo);
  gl::BindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  auto rb = [&](GLuint& id, GLenum format, GLenum attachment) {
    gl::GenRenderbuffers(1, &id);
    gl::BindRenderbuffer(GL_RENDERBUFFER, id);
    gl::RenderbufferStorage(GL_RENDERBUFFER, format, w, h);
    gl::FramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, id);
  };
  rb(t.color, GL_RGBA8, GL_COLOR_ATTACHMENT0);
  rb(t.range, GL_R32F, GL_COLOR_ATTACHMENT1);
  rb(t.object, GL_R32I, GL_COLOR_ATTACHMENT2);
  rb(t.depth, GL_DEPTH_COMPONENT24, GL_DEPTH_ATTACHMENT);
  if (gl::CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throwGl("incomplete framebuffer");
  }
}

// Marks the chunks whose bounds intersect the frustum of `cam` (side planes and near plane).
void Renderer::Impl::cullChunks(const PassCamera& cam) {
  // Inward plane normals in C: x <= tx z, -x <= tx z, y <= ty z, -y <= ty z, z >= near.
  std::array<Eigen::Vector3d, 5> n_W;
  n_W[0] = cam.R_WC * Eigen::Vector3d(-1.0, 0.0, cam.tan_half_x).normalized();
  n_W[1] = cam.R_WC * Eigen::Vector3d(1.0, 0.0, cam.tan_half_x).normalized();
  n_W[2] = cam.R_WC * Eigen::Vector3d(0.0, -1.0, cam.tan_half_y).normalized();
  n_W[3] = cam.R_WC * Eigen::Vector3d(0.0, 1.0, cam.tan_half_y).normalized();
  n_W[4] = cam.R_WC.col(2);
  const std::vector<Eigen::AlignedBox3d>& chunk_bounds = scene->chunk_bounds;
  for (std::size_t c = 0; c < chunk_bounds.size(); ++c) {
    const Eigen::AlignedBox3d& b = chunk_bounds[c];
    bool visible = !b.isEmpty();
    for (int p = 0; p < 5 && visible; ++p) {
      // The box corner farthest along the plane normal.
      const Eigen::Vector3d& n = n_W[static_cast<std::size_t>(p)];
      const Eigen::Vector3d corner(n.x() >= 0 ? b.max().x() : b.min().x(),
                                   n.y() >= 0 ? b.max().y() : b.min().y(),
                                   n.z() >= 0 ? b.max().z() : b.min().z());
      const double offset = p == 4 ? config.near_m : 0.0;
      if (n.dot(corner - cam.p_WC) < offset) visible = false;
    }
    chunk_visible[c] = visible;
  }
}

// Draws the scene for `cam` into the current viewport: one glMultiDrawElements per material.
void Renderer::Impl::drawScene(const PassCamera& cam) {
  cullChunks(cam);
  const std::array<float, 16> mvp = mvpMatrix(cam, config.near_m, config.far_m);
  for (const Program& p : programs) {
    gl::UseProgram(p.id);
    gl::UniformMatrix4fv(p.mvp, 1, GL_FALSE, mvp.data());
    gl::Uniform3f(p.eye, static_cast<float>(cam.p_WC.x()), static_cast<float>(cam.p_WC.y()),
                  static_cast<float>(cam.p_WC.z()));
  }
  const std::vector<RenderScene::Impl::Range>& ranges = scene->ranges;
  int current = -1;
  std::size_t i = 0;
  while (i < ranges.size()) {
    const int m = ranges[i].material;
    draw_counts.clear();
    draw_offsets.clear();
    for (; i < ranges.size() && ranges[i].material == m; ++i) {
      const RenderScene::Impl::Range& r = ranges[i];
      const std::size_t c = static_cast<std::size_t>(r.chunk);
      if (!chunk_visible[c]) continue;
      GLsizei count = r.count;
      std::size_t offset_bytes = r.offset_bytes;
      if (r.lod_count > 0 && cam.lod_error_rad > 0.0) {
        const double bound_m =
            cam.lod_error_rad * scene->chunk_bounds[c].exteriorDistance(cam.p_WC);
        for (int k = 0; k < r.lod_count; ++k) {
          const RenderScene::Impl::Lod& lod =
              scene->lods[static_cast<std::size_t>(r.first_lod + k)];
          if (lod.error_m > bound_m) break;
          count = lod.count;
          offset_bytes = lod.offset_bytes;
        }
      }
      // Consecutive visible ranges are contiguous in the index buffer: merge them.
      const void* off = reinterpret_cast<const void*>(offset_bytes);
      if (!draw_counts.empty() &&
          static_cast<const char*>(draw_offsets.back()) + draw_counts.back() * 4 == off) {
        draw_counts.back() += count;
      } else {
        draw_counts.push_back(count);
        draw_offsets.push_back(off);
      }
    }
    if (draw_counts.empty()) continue;
    const int kind = scene->material_kind[static_cast<std::size_t>(m)];
    if (kind != current) {
      gl::UseProgram(programs[static_cast<std::size_t>(kind)].id);
      current = kind;
    }
    const Eigen::Vector4f& c = scene->material_color[static_cast<std::size_t>(m)];
    gl::Uniform4f(programs[static_cast<std::size_t>(kind)].color, c[0], c[1], c[2], c[3]);
    const GLuint tex = scene->material_texture[static_cast<std::size_t>(m)];
    if (tex != 0) gl::BindTexture(GL_TEXTURE_2D, tex);
    gl::MultiDrawElements(GL_TRIANGLES, draw_counts.data(), GL_UNSIGNED_INT, draw_offsets.data(),
                          static_cast<GLsizei>(draw_counts.size()));
  }
}

void Renderer::Impl::beginPass(const Target& t, unsigned channels) {
  gl::BindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  const GLenum buffers[3] = {
      (channels & kRgb) ? GLenum(GL_COLOR_ATTACHMENT0) : GLenum(GL_NONE),
      (channels & kDepth) ? GLenum(GL_COLOR_ATTACHMENT1) : GLenum(GL_NONE),
      (channels & kObjectId) ? GLenum(GL_COLOR_ATTACHMENT2) : GLenum(GL_NONE)};
  gl::DrawBuffers(3, buffers);
  gl::Viewport(0, 0, t.width, t.height);
  gl::Disable(GL_SCISSOR_TEST);
  const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLint no_hit[4] = {kNoHit, 0, 0, 0};
  if (channels & kRgb) gl::ClearBufferfv(GL_COLOR, 0, zero);
  if (channels & kDepth) gl::ClearBufferfv(GL_COLOR, 1, zero);
  if (channels & kObjectId) gl::ClearBufferiv(GL_COLOR, 2, no_hit);
  gl::Clear(GL_DEPTH_BUFFER_BIT);
}

// Reads the target's requested channels (top row first): colour into `rgb_out` (RGB, tightly
// packed), distance into range_buf, ids into object_buf.
void Renderer::Impl::readBack(const Target& t, unsigned channels, std::uint8_t* rgb_out) {
  const std::size_t n = static_cast<std::size_t>(t.width) * t.height;
  gl::PixelStorei(GL_PACK_ALIGNMENT, 1);
  if (channels & kRgb) {
    gl::ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl::ReadPixels(0, 0, t.width, t.height, GL_RGB, GL_UNSIGNED_BYTE, rgb_out);
  }
  if (channels & kDepth) {
    range_buf.resize(n);
    gl::ReadBuffer(GL_COLOR_ATTACHMENT1);
    gl::ReadPixels(0, 0, t.width, t.height, GL_RED, GL_FLOAT, range_buf.data());
  }
  if (channels & kObjectId) {
    object_buf.resize(n);
    gl::ReadBuffer(GL_COLOR_ATTACHMENT2);
    gl::ReadPixels(0, 0, t.width, t.height, GL_RED_INTEGER, GL_INT, object_buf.data());
  }
}

void Renderer::Impl::sizeView(ViewImage& out, int w, int h, unsigned channels) const {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  out.width = w;
  out.height = h;
  if (channels & kRgb) {
    out.rgb.resize(3 * n);
  } else {
    out.rgb.clear();
  }
  if (channels & kDepth) {
    out.depth_m.resize(n);
  } else {
    out.depth_m.clear();
  }
  if (channels & kObjectId) {
    out.object_id.resize(n);
  } else {
    out.object_id.clear();
  }
}

void Renderer::Impl::renderPinhole(const CameraPose& pose, unsigned channels, ViewImage& out) {
  PassCamera cam;
  cam.R_WC = cameraRotation(pose.heading_rad, pose.elevation_rad);
  cam.p_WC = pose.p_WC;
  cam.tan_half_y = std::tan(0.5 * degToRad(config.vfov_deg));
  cam.tan_half_x = cam.tan_half_y * config.width / config.height;
  cam.lod_error_rad = render_internal::lodErrorRad(cam.tan_half_y, config.height);
  beginPass(view_target, channels);
  drawScene(cam);
  sizeView(out, config.width, config.height, channels);
  readBack(view_target, channels, out.rgb.data());
  const std::size_t n = static_cast<std::size_t>(config.width) * config.height;
  if (channels & kDepth) {
    for (std::size_t i = 0; i < n; ++i) out.depth_m[i] = range_buf[i] * zfactor[i];
  }
  if (channels & kObjectId) std::copy(object_buf.begin(), object_buf.end(), out.object_id.begin());
}

std::mutex& render_internal::contextMutex() {
  static std::mutex mutex;
  return mutex;
}

OSMesaContext render_internal::createContext(OSMesaContext share) {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  gl::load();
  const std::lock_guard<std::mutex> lock(contextMutex());
  OSMesaContext context = OSMesaCreateContextAttribs(attribs, share);
  if (!context) throwGl("OSMesaCreateContextAttribs failed (OpenGL 3.3 core)");
  return context;
}

RenderScene::RenderScene(const Scene& scene, bool textures) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.textures = textures;
  m.context = render_internal::createContext(nullptr);
  m.dummy_buffer.assign(4, 0);
  if (!OSMesaMakeCurrent(m.context, m.dummy_buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
    throwGl("OSMesaMakeCurrent failed");
  }
  m.stats.gl_renderer = reinterpret_cast<const char*>(gl::GetString(GL_RENDERER));
  m.upload(scene);
  if (gl::GetError() != GL_NO_ERROR) throwGl("scene upload failed");
  // Nothing draws with this context again: it is not left current in the uploading thread.
  OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
}

RenderScene::~RenderScene() = default;

// The share group's objects go with its last context; renderers hold the scene, so this is the
// last one.
RenderScene::Impl::~Impl() {
  if (!context) return;
  const std::lock_guard<std::mutex> lock(render_internal::contextMutex());
  OSMesaDestroyContext(context);
}

bool RenderScene::textures() const { return impl_->textures; }
const RenderStats& RenderScene::stats() const { return impl_->stats; }

Renderer::Renderer(const Scene& scene, const RenderConfig& config, const std::string& source)
    : impl_(std::make_unique<Impl>()) {
  validateRenderConfig(config, source);
  impl_->init(std::make_shared<const RenderScene>(scene, config.textures), config);
}

Renderer::Renderer(std::shared_ptr<const RenderScene> scene, const RenderConfig& config,
                   const std::string& source)
    : impl_(std::make_unique<Impl>()) {
  validateRenderConfig(config, source);
  NAVBRIDGE_CHECK(scene != nullptr, "Renderer: null RenderScene");
  NAVBRIDGE_CHECK(scene->textures() == config.textures,
                  "Renderer: config.textures differs from the RenderScene's");
  impl_->init(std::move(scene), config);
}

void Renderer::Impl::init(std::shared_ptr<const RenderScene> owner, const RenderConfig& cfg) {
  Impl& m = *this;
  m.config = cfg;
  m.scene_owner = std::move(owner);
  m.scene = m.scene_owner->impl_.get();
  m.stats = m.scene->stats;
  m.context = render_internal::createContext(m.scene->context);
  m.dummy_buffer.assign(4, 0);
  m.makeCurrent();

  for (int kind = 0; kind < 3; ++kind) {
    const std::string fs_source = std::string("#version 330\n#define TEXTURED ") +
                                  (kind > 0 ? "1" : "0") + "\n#define MASKED " +
                                  (kind == 2 ? "1" : "0") + "\n" + kFragmentShaderBody;
    const GLuint vs = compileShader(GL_VERTEX_SHADER, kVertexShader);
    const GLuint fs = compileShader(GL_FRAGMENT_SHADER, fs_source.c_str());
    Impl::Program& p = m.programs[static_cast<std::size_t>(kind)];
    p.id = gl::CreateProgram();
    gl::AttachShader(p.id, vs);
    gl::AttachShader(p.id, fs);
    gl::LinkProgram(p.id);
    GLint ok = 0;
    gl::GetProgramiv(p.id, GL_LINK_STATUS, &ok);
    if (!ok) throwGl("shader program link failed");
    gl::DeleteShader(vs);
    gl::DeleteShader(fs);
    gl::UseProgram(p.id);
    p.mvp = gl::GetUniformLocation(p.id, "u_mvp");
    p.eye = gl::GetUniformLocation(p.id, "u_eye");
    p.color = gl::GetUniformLocation(p.id, "u_color");
    p.texture = gl::GetUniformLocation(p.id, "u_texture");
    if (p.texture >= 0) gl::Uniform1i(p.texture, 0);
  }
  gl::ActiveTexture(GL_TEXTURE0);

  // The vertex array (a container object, one per context) over the shared buffers.
  using render_internal::GpuVertex;
  gl::GenVertexArrays(1, &m.vao);
  gl::BindVertexArray(m.vao);
  gl::BindBuffer(GL_ARRAY_BUFFER, m.scene->vbo);
  gl::BindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.scene->ibo);
  const GLsizei stride = sizeof(GpuVertex);
  gl::EnableVertexAttribArray(0);
  gl::VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offsetof(GpuVertex, p)));
  gl::EnableVertexAttribArray(1);
  gl::VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offsetof(GpuVertex, n)));
  gl::EnableVertexAttribArray(2);
  gl::VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offsetof(GpuVertex, uv)));
  gl::EnableVertexAttribArray(3);
  gl::VertexAttribIPointer(3, 1, GL_INT, stride,
                           reinterpret_cast<const void*>(offsetof(GpuVertex, object)));
  m.chunk_visible.resize(m.scene->chunk_bounds.size());
  m.draw_counts.reserve(m.scene->ranges.size());
  m.draw_offsets.reserve(m.scene->ranges.size());

  m.face_px = cfg.cubeFacePx();
  m.face_stride = m.face_px + 2;
  m.createTarget(m.view_target, cfg.width, cfg.height);
  m.createTarget(m.cube_target, m.face_stride, 6 * m.face_stride);
  gl::Enable(GL_DEPTH_TEST);
  gl::DepthFunc(GL_LESS);
  if (cfg.cull_back_faces) {
    gl::Enable(GL_CULL_FACE);
    gl::CullFace(GL_BACK);
    gl::FrontFace(GL_CW);  // the vertical flip of the projection reverses the winding
  }
  if (gl::GetError() != GL_NO_ERROR) throwGl("set-up failed");

  // z-depth / range for each pixel of a pinhole view.
  const double f = focalLengthPx(cfg);
  m.zfactor.resize(static_cast<std::size_t>(cfg.width) * cfg.height);
  for (int v = 0; v < cfg.height; ++v) {
    for (int u = 0; u < cfg.width; ++u) {
      const double x = (u + 0.5 - 0.5 * cfg.width) / f;
      const double y = (v + 0.5 - 0.5 * cfg.height) / f;
      m.zfactor[static_cast<std::size_t>(v) * cfg.width + u] =
          static_cast<float>(1.0 / std::sqrt(x * x + y * y + 1.0));
    }
  }
}

// The context's own objects (programs, framebuffers, vertex array) are deleted before it goes:
// programs live in the share group, which outlives this renderer.
Renderer::Impl::~Impl() {
  if (!context) return;
  if (OSMesaMakeCurrent(context, dummy_buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
    for (Program& p : programs) {
      if (p.id) gl::DeleteProgram(p.id);
    }
    deleteTarget(view_target);
    deleteTarget(cube_target);
    if (vao) gl::DeleteVertexArrays(1, &vao);
  }
  const std::lock_guard<std::mutex> lock(render_internal::contextMutex());
  OSMesaDestroyContext(context);
}

void Renderer::Impl::deleteTarget(Target& t) {
  if (t.fbo) gl::DeleteFramebuffers(1, &t.fbo);
  const GLuint rbs[4] = {t.color, t.range, t.object, t.depth};
  for (const GLuint rb : rbs) {
    if (rb) gl::DeleteRenderbuffers(1, &rb);
  }
  t = Target{};
}

Renderer::~Renderer() = default;

const RenderConfig& Renderer::config() const { return impl_->config; }
const RenderStats& Renderer::stats() const { return impl_->stats; }

void Renderer::renderView(const CameraPose& pose, unsigned channels, ViewImage& out) {
  impl_->makeCurrent();
  impl_->renderPinhole(pose, channels, out);
}

namespace {

void writePng(const cv::Mat& img, const std::string& path) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write PNG: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot write PNG");
}

}  // namespace

void writeRgbPng(const ViewImage& view, const std::string& path) {
  NAVBRIDGE_CHECK(view.rgb.size() == static_cast<std::size_t>(view.width) * view.height * 3,
                  "writeRgbPng: no RGB image");
  cv::Mat rgb(view.height, view.width, CV_8UC3, const_cast<std::uint8_t*>(view.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  writePng(bgr, path);
}

void writeDepthPng(const ViewImage& view, const std::string& path) {
  NAVBRIDGE_CHECK(view.depth_m.size() == static_cast<std::size_t>(view.width) * view.height,
                  "writeDepthPng: no depth image");
  cv::Mat out(view.height, view.width, CV_16UC1);
  for (int i = 0; i < view.width * view.height; ++i) {
    const double q =
        std::round(static_cast<double>(view.depth_m[static_cast<std::size_t>(i)]) * 4000.0);
    out.ptr<std::uint16_t>()[i] = static_cast<std::uint16_t>(std::clamp(q, 0.0, 65535.0));
  }
  writePng(out, path);
}

void writeObjectIdPng(const ViewImage& view, const std::string& path) {
  NAVBRIDGE_CHECK(view.object_id.size() == static_cast<std::size_t>(view.width) * view.height,
                  "writeObjectIdPng: no object-id image");
  cv::Mat out(view.height, view.width, CV_16UC1);
  for (int i = 0; i < view.width * view.height; ++i) {
    const std::int64_t q =
        static_cast<std::int64_t>(view.object_id[static_cast<std::size_t>(i)]) + 2;
    out.ptr<std::uint16_t>()[i] = static_cast<std::uint16_t>(std::clamp<std::int64_t>(q, 0, 65535));
  }
  writePng(out, path);
}

ViewImage readRgbPng(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw InputError(path, "", "cannot read image");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ViewImage v;
  v.width = rgb.cols;
  v.height = rgb.rows;
  v.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  return v;
}

}  // namespace navbridge::sim
