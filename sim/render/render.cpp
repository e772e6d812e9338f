// OSMesa renderer. One draw pass writes three targets of a framebuffer object: colour (RGBA8),
// distance from the optical centre (R32F) and object id (R32I). Pinhole views convert the
// distance to z-depth with a per-pixel factor; the cube-map path renders six 90-degree faces
// (plus a one-pixel border so that bilinear lookups never cross a face edge) into one atlas and
// resamples views from it with precomputed maps.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/render/render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

#include "sim/core/angles.h"
#include "sim/core/error.h"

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

namespace {

// The OpenGL entry points, taken from OSMesa itself. A process may hold a second GL library
// (libtorch brings libOpenGL), and plain gl* calls bind to whichever one the dynamic loader met
// first; libOpenGL's need a GLX context (its glGetString returns null). OSMesaGetProcAddress
// answers for OSMesa alone.
namespace gl {
// clang-format off
#define NAVBRIDGE_GL_FUNCTIONS(X) \
  X(ActiveTexture) X(AttachShader) X(BindBuffer) X(BindFramebuffer) X(BindRenderbuffer) \
  X(BindTexture) X(BindVertexArray) X(BufferData) X(CheckFramebufferStatus) X(Clear) \
  X(ClearBufferfv) X(ClearBufferiv) X(CompileShader) X(CreateProgram) X(CreateShader) \
  X(CullFace) X(DeleteShader) X(DepthFunc) X(Disable) X(DrawBuffers) X(Enable) \
  X(EnableVertexAttribArray) X(FramebufferRenderbuffer) X(FrontFace) X(GenBuffers) \
  X(GenFramebuffers) X(GenRenderbuffers) X(GenTextures) X(GenVertexArrays) \
  X(GenerateMipmap) X(GetError) X(GetProgramiv) X(GetShaderInfoLog) X(GetShaderiv) \
  X(GetString) X(GetUniformLocation) X(LinkProgram) X(MultiDrawElements) X(PixelStorei) \
  X(ReadBuffer) X(ReadPixels) X(RenderbufferStorage) X(Scissor) X(ShaderSource) \
  X(TexImage2D) X(TexParameteri) X(Uniform1i) X(Uniform3f) X(Uniform4f) \
  X(UniformMatrix4fv) X(UseProgram) X(VertexAttribIPointer) X(VertexAttribPointer) \
  X(Viewport)
// clang-format on
#define NAVBRIDGE_GL_POINTER(name) decltype(&::gl##name) name = nullptr;
NAVBRIDGE_GL_FUNCTIONS(NAVBRIDGE_GL_POINTER)
#undef NAVBRIDGE_GL_POINTER

// Fills the pointers once per process; std::runtime_error naming a function OSMesa lacks.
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

}  // namespace gl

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

// A camera for one GL pass: rotation, position and the tangent half-extents of its frustum.
struct PassCamera {
  Eigen::Matrix3d R_WC;
  Eigen::Vector3d p_WC;
  double tan_half_x = 1.0;
  double tan_half_y = 1.0;
};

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

// The six cube faces, world-aligned: headings 0, 90, 180, 270 deg, then up and down.
Eigen::Matrix3d cubeFaceRotation(int face) {
  if (face < 4) return cameraRotation(face * kPi / 2.0, 0.0);
  Eigen::Matrix3d R;
  const Eigen::Vector3d right = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d forward(0.0, 0.0, face == 4 ? 1.0 : -1.0);
  R.col(0) = right;
  R.col(1) = forward.cross(right);
  R.col(2) = forward;
  return R;
}

// Which face a direction in W falls on (the largest component), as cubeFaceRotation numbers it.
int cubeFaceOf(const Eigen::Vector3d& d) {
  const double ax = std::abs(d.x()), ay = std::abs(d.y()), az = std::abs(d.z());
  if (az >= ax && az >= ay) return d.z() > 0.0 ? 4 : 5;
  if (ay >= ax) return d.y() > 0.0 ? 0 : 2;
  return d.x() > 0.0 ? 1 : 3;
}

// Resampling maps from the cube atlas to one image.
struct CubeMaps {
  cv::Mat fixed_xy;                   // CV_16SC2, for cv::remap's fast bilinear path
  cv::Mat fixed_a;                    // CV_16UC1
  std::vector<std::int32_t> nearest;  // atlas pixel index per output pixel
};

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

struct Renderer::Impl {
  RenderConfig config;
  RenderStats stats;
  OSMesaContext context = nullptr;
  std::vector<std::uint8_t> dummy_buffer;  // OSMesa's default framebuffer (unused, 1x1)
  GLuint vao = 0, vbo = 0, ibo = 0;
  // Shader programs by material kind: 0 flat colour, 1 textured, 2 textured with alpha mask.
  struct Program {
    GLuint id = 0;
    GLint mvp = -1, eye = -1, color = -1, texture = -1;
  };
  std::array<Program, 3> programs;

  // Framebuffers: one for pinhole views, one for the cube atlas.
  struct Target {
    GLuint fbo = 0, color = 0, range = 0, object = 0, depth = 0;
    int width = 0, height = 0;
  };
  Target view_target, cube_target;

  // Draw data: the index buffer is sorted by (material, chunk); each (material, chunk) range is
  // one entry. Chunks are spatial cells with tight bounds, culled per pass against the frustum.
  struct Range {
    int material;
    int chunk;
    GLsizei count;
    std::size_t offset_bytes;
  };
  std::vector<Range> ranges;
  std::vector<Eigen::AlignedBox3d> chunk_bounds;
  std::vector<Eigen::Vector4f> material_color;  // sRGB-encoded base colour
  std::vector<GLuint> material_texture;         // 0: none
  std::vector<int> material_kind;               // index into programs
  std::map<GLuint, bool> texture_has_alpha;
  std::vector<GLuint> textures;
  // Per-pass scratch (no allocation once sized).
  std::vector<char> chunk_visible;
  std::vector<GLsizei> draw_counts;
  std::vector<const void*> draw_offsets;

  // Read-back buffers.
  std::vector<float> range_buf;
  std::vector<std::int32_t> object_buf;

  // Cube map: the atlas (6 faces of (F + 2) pixels stacked vertically) as read back.
  int face_px = 0;
  int face_stride = 0;  // F + 2
  cv::Mat atlas_rgb;    // CV_8UC3, (6 * stride) x stride
  std::vector<float> atlas_range;
  std::vector<std::int32_t> atlas_object;
  unsigned atlas_channels = 0;
  // Maps of the 36 views for the base heading they were built for.
  std::vector<CubeMaps> view_maps;
  double view_maps_base = std::numeric_limits<double>::quiet_NaN();
  CubeMaps scratch_maps;
  CubeMaps equirect_maps;
  double equirect_base = std::numeric_limits<double>::quiet_NaN();
  std::vector<float> zfactor;  // z-depth / range, per pixel of a pinhole view
  cv::Mat map_x, map_y;        // float scratch for building maps

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  // Also runs when the constructor throws after creating the context.
  ~Impl() {
    if (context) OSMesaDestroyContext(context);
  }

  void makeCurrent() {
    if (!OSMesaMakeCurrent(context, dummy_buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      throwGl("OSMesaMakeCurrent failed");
    }
  }

  void createTarget(Target& t, int w, int h) {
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

  void upload(const Scene& scene, const std::string& source) {
    // Vertices are duplicated where triangles of different objects share them (the object id is
    // a flat per-vertex attribute).
    struct GpuVertex {
      float p[3];
      float n[3];
      float uv[2];
      std::int32_t object;
    };
    std::vector<GpuVertex> verts;
    verts.reserve(scene.vertices.size());
    std::vector<int> first_copy(scene.vertices.size(), -1);
    std::unordered_map<std::uint64_t, int> extra;
    auto vertexFor = [&](int v, int object) {
      int& first = first_copy[static_cast<std::size_t>(v)];
      auto make = [&] {
        GpuVertex g{};
        const Eigen::Vector3f& p = scene.vertices[static_cast<std::size_t>(v)];
        const Eigen::Vector3f n = scene.normals.empty()
                                      ? Eigen::Vector3f::UnitZ()
                                      : scene.normals[static_cast<std::size_t>(v)];
        g.p[0] = p.x(), g.p[1] = p.y(), g.p[2] = p.z();
        g.n[0] = n.x(), g.n[1] = n.y(), g.n[2] = n.z();
        if (!scene.uvs.empty()) {
          g.uv[0] = scene.uvs[static_cast<std::size_t>(v)].x();
          g.uv[1] = scene.uvs[static_cast<std::size_t>(v)].y();
        }
        g.object = object;
        verts.push_back(g);
        return static_cast<int>(verts.size()) - 1;
      };
      if (first < 0) {
        first = make();
        return first;
      }
      if (verts[static_cast<std::size_t>(first)].object == object) return first;
      const std::uint64_t key =
          (static_cast<std::uint64_t>(v) << 32) ^ static_cast<std::uint32_t>(object);
      auto it = extra.find(key);
      if (it != extra.end()) return it->second;
      const int id = make();
      extra.emplace(key, id);
      return id;
    };

    // Spatial chunks: a grid over the scene bounds with about 512 triangles a cell.
    const std::size_t n_tri = scene.triangles.size();
    Eigen::AlignedBox3d bounds;
    bounds.setEmpty();
    for (const auto& v : scene.vertices) bounds.extend(v.cast<double>());
    const Eigen::Vector3d extent = bounds.sizes().cwiseMax(1e-3);
    const double cells = std::clamp(static_cast<double>(n_tri) / 512.0, 1.0, 4096.0);
    const double cell = std::cbrt(extent.prod() / cells);
    Eigen::Vector3i dims;
    for (int a = 0; a < 3; ++a) {
      dims[a] = std::clamp(static_cast<int>(std::ceil(extent[a] / cell)), 1, 64);
    }
    std::vector<int> tri_chunk(n_tri);
    for (std::size_t t = 0; t < n_tri; ++t) {
      const Eigen::Vector3i& tri = scene.triangles[t];
      const Eigen::Vector3d c =
          (scene.vertices[tri[0]] + scene.vertices[tri[1]] + scene.vertices[tri[2]])
              .cast<double>() /
          3.0;
      Eigen::Vector3i ix;
      for (int a = 0; a < 3; ++a) {
        ix[a] = std::clamp(static_cast<int>((c[a] - bounds.min()[a]) / extent[a] * dims[a]), 0,
                           dims[a] - 1);
      }
      tri_chunk[t] = (ix[2] * dims[1] + ix[1]) * dims[0] + ix[0];
    }
    const int n_chunks = dims.prod();
    chunk_bounds.assign(static_cast<std::size_t>(n_chunks), Eigen::AlignedBox3d());
    for (auto& b : chunk_bounds) b.setEmpty();

    std::vector<std::size_t> order(n_tri);
    for (std::size_t t = 0; t < n_tri; ++t) order[t] = t;
    const int n_materials = std::max<int>(1, static_cast<int>(scene.materials.size()));
    auto materialOf = [&](std::size_t t) {
      const int m = scene.triangle_material.empty() ? 0 : scene.triangle_material[t];
      return (m >= 0 && m < n_materials) ? m : 0;
    };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const int ma = materialOf(a), mb = materialOf(b);
      return ma != mb ? ma < mb : tri_chunk[a] < tri_chunk[b];
    });
    std::vector<std::uint32_t> indices;
    indices.reserve(3 * n_tri);
    ranges.clear();
    for (std::size_t k = 0; k < n_tri; ++k) {
      const std::size_t t = order[k];
      const int m = materialOf(t);
      const int ch = tri_chunk[t];
      const int object = scene.triangle_object.empty() ? -1 : scene.triangle_object[t];
      if (ranges.empty() || ranges.back().material != m || ranges.back().chunk != ch) {
        ranges.push_back({m, ch, 0, indices.size() * sizeof(std::uint32_t)});
      }
      for (int j = 0; j < 3; ++j) {
        const int v = scene.triangles[t][j];
        indices.push_back(static_cast<std::uint32_t>(vertexFor(v, object)));
        chunk_bounds[static_cast<std::size_t>(ch)].extend(
            scene.vertices[static_cast<std::size_t>(v)].cast<double>());
      }
      ranges.back().count += 3;
    }
    stats.draw_chunks = ranges.size();
    chunk_visible.resize(chunk_bounds.size());
    draw_counts.reserve(ranges.size());
    draw_offsets.reserve(ranges.size());

    gl::GenVertexArrays(1, &vao);
    gl::BindVertexArray(vao);
    gl::GenBuffers(1, &vbo);
    gl::BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl::BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(GpuVertex)),
                   verts.data(), GL_STATIC_DRAW);
    gl::GenBuffers(1, &ibo);
    gl::BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
    gl::BufferData(GL_ELEMENT_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)), indices.data(),
                   GL_STATIC_DRAW);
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

    // Materials and textures (one GL texture per distinct file).
    material_color.assign(static_cast<std::size_t>(n_materials), Eigen::Vector4f::Ones());
    material_texture.assign(static_cast<std::size_t>(n_materials), 0);
    material_kind.assign(static_cast<std::size_t>(n_materials), 0);
    std::map<std::string, GLuint> by_path;
    for (int m = 0; m < static_cast<int>(scene.materials.size()); ++m) {
      const Material& mat = scene.materials[static_cast<std::size_t>(m)];
      Eigen::Vector4f c = mat.base_color;
      for (int k = 0; k < 3; ++k) c[k] = std::pow(std::clamp(c[k], 0.0f, 1.0f), 1.0f / 2.2f);
      material_color[static_cast<std::size_t>(m)] = c;
      if (!config.textures || mat.base_color_texture.empty()) continue;
      auto it = by_path.find(mat.base_color_texture);
      if (it == by_path.end()) {
        it = by_path.emplace(mat.base_color_texture, loadTexture(mat.base_color_texture)).first;
      }
      material_texture[static_cast<std::size_t>(m)] = it->second;
      if (it->second != 0) {
        material_kind[static_cast<std::size_t>(m)] = texture_has_alpha[it->second] ? 2 : 1;
      }
    }
    (void)source;
  }

  GLuint loadTexture(const std::string& path) {
    cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (img.empty()) {
      stats.textures_missing.push_back(path);
      return 0;
    }
    if (img.depth() != CV_8U) img.convertTo(img, CV_8U, img.depth() == CV_16U ? 1.0 / 257 : 1.0);
    cv::Mat texels;
    switch (img.channels()) {
      case 1:
        cv::cvtColor(img, texels, cv::COLOR_GRAY2RGBA);
        break;
      case 3:
        cv::cvtColor(img, texels, cv::COLOR_BGR2RGBA);
        break;
      default:
        cv::cvtColor(img, texels, cv::COLOR_BGRA2RGBA);
        break;
    }
    // Texture coordinate v = 0 is the image's bottom row (Scene::uvs); GL's t = 0 is the first
    // row uploaded.
    cv::flip(texels, texels, 0);
    bool has_alpha = false;
    if (img.channels() == 4) {
      double lo = 255.0;
      cv::Mat alpha;
      cv::extractChannel(texels, alpha, 3);
      cv::minMaxLoc(alpha, &lo);
      has_alpha = lo < 128.0;
    }
    GLuint tex = 0;
    gl::GenTextures(1, &tex);
    gl::BindTexture(GL_TEXTURE_2D, tex);
    gl::PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl::TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, texels.cols, texels.rows, 0, GL_RGBA,
                   GL_UNSIGNED_BYTE, texels.data);
    gl::GenerateMipmap(GL_TEXTURE_2D);
    gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    textures.push_back(tex);
    texture_has_alpha[tex] = has_alpha;
    ++stats.textures_loaded;
    return tex;
  }

  // Marks the chunks whose bounds intersect the frustum of `cam` (side planes and near plane).
  void cullChunks(const PassCamera& cam) {
    // Inward plane normals in C: x <= tx z, -x <= tx z, y <= ty z, -y <= ty z, z >= near.
    std::array<Eigen::Vector3d, 5> n_W;
    n_W[0] = cam.R_WC * Eigen::Vector3d(-1.0, 0.0, cam.tan_half_x).normalized();
    n_W[1] = cam.R_WC * Eigen::Vector3d(1.0, 0.0, cam.tan_half_x).normalized();
    n_W[2] = cam.R_WC * Eigen::Vector3d(0.0, -1.0, cam.tan_half_y).normalized();
    n_W[3] = cam.R_WC * Eigen::Vector3d(0.0, 1.0, cam.tan_half_y).normalized();
    n_W[4] = cam.R_WC.col(2);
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
  void drawScene(const PassCamera& cam) {
    cullChunks(cam);
    const std::array<float, 16> mvp = mvpMatrix(cam, config.near_m, config.far_m);
    for (const Program& p : programs) {
      gl::UseProgram(p.id);
      gl::UniformMatrix4fv(p.mvp, 1, GL_FALSE, mvp.data());
      gl::Uniform3f(p.eye, static_cast<float>(cam.p_WC.x()), static_cast<float>(cam.p_WC.y()),
                    static_cast<float>(cam.p_WC.z()));
    }
    int current = -1;
    std::size_t i = 0;
    while (i < ranges.size()) {
      const int m = ranges[i].material;
      draw_counts.clear();
      draw_offsets.clear();
      for (; i < ranges.size() && ranges[i].material == m; ++i) {
        const Range& r = ranges[i];
        if (!chunk_visible[static_cast<std::size_t>(r.chunk)]) continue;
        // Consecutive visible ranges are contiguous in the index buffer: merge them.
        const void* off = reinterpret_cast<const void*>(r.offset_bytes);
        if (!draw_counts.empty() &&
            static_cast<const char*>(draw_offsets.back()) + draw_counts.back() * 4 == off) {
          draw_counts.back() += r.count;
        } else {
          draw_counts.push_back(r.count);
          draw_offsets.push_back(off);
        }
      }
      if (draw_counts.empty()) continue;
      const int kind = material_kind[static_cast<std::size_t>(m)];
      if (kind != current) {
        gl::UseProgram(programs[static_cast<std::size_t>(kind)].id);
        current = kind;
      }
      const Eigen::Vector4f& c = material_color[static_cast<std::size_t>(m)];
      gl::Uniform4f(programs[static_cast<std::size_t>(kind)].color, c[0], c[1], c[2], c[3]);
      const GLuint tex = material_texture[static_cast<std::size_t>(m)];
      if (tex != 0) gl::BindTexture(GL_TEXTURE_2D, tex);
      gl::MultiDrawElements(GL_TRIANGLES, draw_counts.data(), GL_UNSIGNED_INT, draw_offsets.data(),
                            static_cast<GLsizei>(draw_counts.size()));
    }
  }

  void beginPass(const Target& t, unsigned channels) {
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
  void readBack(const Target& t, unsigned channels, std::uint8_t* rgb_out) {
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

  void sizeView(ViewImage& out, int w, int h, unsigned channels) const {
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

  void renderPinhole(const CameraPose& pose, unsigned channels, ViewImage& out) {
    PassCamera cam;
    cam.R_WC = cameraRotation(pose.heading_rad, pose.elevation_rad);
    cam.p_WC = pose.p_WC;
    cam.tan_half_y = std::tan(0.5 * degToRad(config.vfov_deg));
    cam.tan_half_x = cam.tan_half_y * config.width / config.height;
    beginPass(view_target, channels);
    drawScene(cam);
    sizeView(out, config.width, config.height, channels);
    readBack(view_target, channels, out.rgb.data());
    const std::size_t n = static_cast<std::size_t>(config.width) * config.height;
    if (channels & kDepth) {
      for (std::size_t i = 0; i < n; ++i) out.depth_m[i] = range_buf[i] * zfactor[i];
    }
    if (channels & kObjectId)
      std::copy(object_buf.begin(), object_buf.end(), out.object_id.begin());
  }

  void renderCube(const Eigen::Vector3d& p_WC, unsigned channels) {
    PassCamera cam;
    cam.p_WC = p_WC;
    // The face covers 90 degrees over face_px pixels; the border extends it by one pixel a side.
    cam.tan_half_x = cam.tan_half_y = static_cast<double>(face_stride) / face_px;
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

  // Atlas coordinates (x, y in pixels, centres at integers as cv::remap wants) of direction d.
  void atlasCoord(const Eigen::Vector3d& d, float& x, float& y) const {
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
  void buildMaps(int w, int h, Ray&& ray, CubeMaps& maps) {
    map_x.create(h, w, CV_32FC1);
    map_y.create(h, w, CV_32FC1);
    maps.nearest.resize(static_cast<std::size_t>(w) * h);
    const int atlas_w = face_stride, atlas_h = 6 * face_stride;
    for (int v = 0; v < h; ++v) {
      float* mx = map_x.ptr<float>(v);
      float* my = map_y.ptr<float>(v);
      for (int u = 0; u < w; ++u) {
        atlasCoord(ray(u + 0.5, v + 0.5), mx[u], my[u]);
        const int nx = std::clamp(static_cast<int>(std::lround(mx[u])), 0, atlas_w - 1);
        const int ny = std::clamp(static_cast<int>(std::lround(my[u])), 0, atlas_h - 1);
        maps.nearest[static_cast<std::size_t>(v) * w + u] = ny * atlas_w + nx;
      }
    }
    cv::convertMaps(map_x, map_y, maps.fixed_xy, maps.fixed_a, CV_16SC2);
  }

  void buildViewMaps(double heading_rad, double elevation_rad, CubeMaps& maps) {
    const Eigen::Matrix3d R = cameraRotation(heading_rad, elevation_rad);
    const double f = focalLengthPx(config);
    const double cx = 0.5 * config.width, cy = 0.5 * config.height;
    buildMaps(
        config.width, config.height,
        [&](double u, double v) {
          return Eigen::Vector3d(R * Eigen::Vector3d((u - cx) / f, (v - cy) / f, 1.0));
        },
        maps);
  }

  void resample(const CubeMaps& maps, int w, int h, unsigned channels, const float* zf,
                ViewImage& out) {
    NAVBRIDGE_CHECK((channels & ~atlas_channels) == 0,
                    "resampling channels the cube map was not rendered with");
    sizeView(out, w, h, channels);
    const std::size_t n = static_cast<std::size_t>(w) * h;
    if (channels & kRgb) {
      cv::Mat dst(h, w, CV_8UC3, out.rgb.data());
      cv::remap(atlas_rgb, dst, maps.fixed_xy, maps.fixed_a, cv::INTER_LINEAR,
                cv::BORDER_REPLICATE);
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
};

Renderer::Renderer(const Scene& scene, const RenderConfig& config, const std::string& source)
    : impl_(std::make_unique<Impl>()) {
  validateRenderConfig(config, source);
  Impl& m = *impl_;
  m.config = config;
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
  m.context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!m.context) throwGl("OSMesaCreateContextAttribs failed (OpenGL 3.3 core)");
  m.dummy_buffer.assign(4, 0);
  m.makeCurrent();
  m.stats.gl_renderer = reinterpret_cast<const char*>(gl::GetString(GL_RENDERER));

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

  m.upload(scene, source);

  m.face_px = config.cubeFacePx();
  m.face_stride = m.face_px + 2;
  m.createTarget(m.view_target, config.width, config.height);
  m.createTarget(m.cube_target, m.face_stride, 6 * m.face_stride);
  gl::Enable(GL_DEPTH_TEST);
  gl::DepthFunc(GL_LESS);
  if (config.cull_back_faces) {
    gl::Enable(GL_CULL_FACE);
    gl::CullFace(GL_BACK);
    gl::FrontFace(GL_CW);  // the vertical flip of the projection reverses the winding
  }
  if (gl::GetError() != GL_NO_ERROR) throwGl("set-up failed");

  // z-depth / range for each pixel of a pinhole view.
  const double f = focalLengthPx(config);
  m.zfactor.resize(static_cast<std::size_t>(config.width) * config.height);
  for (int v = 0; v < config.height; ++v) {
    for (int u = 0; u < config.width; ++u) {
      const double x = (u + 0.5 - 0.5 * config.width) / f;
      const double y = (v + 0.5 - 0.5 * config.height) / f;
      m.zfactor[static_cast<std::size_t>(v) * config.width + u] =
          static_cast<float>(1.0 / std::sqrt(x * x + y * y + 1.0));
    }
  }
}

Renderer::~Renderer() = default;

const RenderConfig& Renderer::config() const { return impl_->config; }
const RenderStats& Renderer::stats() const { return impl_->stats; }

void Renderer::renderView(const CameraPose& pose, unsigned channels, ViewImage& out) {
  impl_->makeCurrent();
  impl_->renderPinhole(pose, channels, out);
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
  if (m.view_maps.empty() || !(m.view_maps_base == base_heading_rad)) {
    m.view_maps.resize(kPanoramaViews);
    for (int k = 0; k < kPanoramaViews; ++k) {
      m.buildViewMaps(panoramaViewHeading(k, base_heading_rad), panoramaViewElevation(k),
                      m.view_maps[static_cast<std::size_t>(k)]);
    }
    m.view_maps_base = base_heading_rad;
  }
  for (int k = 0; k < kPanoramaViews; ++k) {
    m.resample(m.view_maps[static_cast<std::size_t>(k)], m.config.width, m.config.height, channels,
               m.zfactor.data(), out.views[static_cast<std::size_t>(k)]);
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
    m.buildMaps(
        w, h,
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
