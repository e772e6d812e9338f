#pragma once

// What the parts of the renderer share: render.cpp (context, draw pass, pinhole views, image
// files), render_upload.cpp (the scene's buffers and textures) and render_cubemap.cpp (the
// cube-map path). Internal to navbridge_render: it holds OSMesa and OpenCV types.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <opencv2/core.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sim/render/render.h"

namespace navbridge::sim {
namespace render_internal {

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
  X(CullFace) X(DeleteFramebuffers) X(DeleteProgram) X(DeleteRenderbuffers) X(DeleteShader) \
  X(DeleteVertexArrays) X(DepthFunc) X(Disable) X(DrawBuffers) X(Enable) \
  X(EnableVertexAttribArray) X(FramebufferRenderbuffer) X(FrontFace) X(GenBuffers) \
  X(GenFramebuffers) X(GenRenderbuffers) X(GenTextures) X(GenVertexArrays) \
  X(GenerateMipmap) X(GetError) X(GetProgramiv) X(GetShaderInfoLog) X(GetShaderiv) \
  X(GetString) X(GetUniformLocation) X(LinkProgram) X(MultiDrawElements) X(PixelStorei) \
  X(ReadBuffer) X(ReadPixels) X(RenderbufferStorage) X(Scissor) X(ShaderSource) \
  X(TexImage2D) X(TexParameteri) X(Uniform1i) X(Uniform3f) X(Uniform4f) \
  X(UniformMatrix4fv) X(UseProgram) X(VertexAttribIPointer) X(VertexAttribPointer) \
  X(Viewport)
// clang-format on

#define NAVBRIDGE_GL_POINTER(name) extern decltype(&::gl##name) name;
NAVBRIDGE_GL_FUNCTIONS(NAVBRIDGE_GL_POINTER)
#undef NAVBRIDGE_GL_POINTER

// Fills the pointers once per process; std::runtime_error naming a function OSMesa lacks.
void load();

}  // namespace gl

// A camera for one GL pass: rotation, position and the tangent half-extents of its frustum.
struct PassCamera {
  Eigen::Matrix3d R_WC;
  Eigen::Vector3d p_WC;
  double tan_half_x = 1.0;
  double tan_half_y = 1.0;
  // The error a simplified chunk may have per metre of its distance from the camera (radians,
  // lodErrorRad); 0 draws every chunk in full.
  double lod_error_rad = 0.0;
};

// Half the angle of a pixel at the midpoint of an image edge, for an image of `pixels` across
// 2 tan_half (the smallest pixels but those towards the corners): the error bound of simplified
// geometry per metre of distance, in radians.
double lodErrorRad(double tan_half, int pixels);

// Resampling maps from the cube atlas to one image.
struct CubeMaps {
  cv::Mat fixed_xy;                   // CV_16SC2, for cv::remap's fast bilinear path
  cv::Mat fixed_a;                    // CV_16UC1
  std::vector<std::int32_t> nearest;  // atlas pixel index per output pixel
};

// The maps of the 36 panorama views of `config` whose step 0 faces `base_heading_rad`, built once
// per process for each (view size, field of view, face size, base heading) and shared
// read-only by every renderer (thread-safe).
std::shared_ptr<const std::vector<CubeMaps>> panoramaMaps(const RenderConfig& config, int face_px,
                                                          double base_heading_rad);

// Serialises OSMesa context creation and destruction across threads.
std::mutex& contextMutex();
// A new OpenGL 3.3 core context sharing objects with `share` (may be null);
// std::runtime_error when OSMesa cannot make one.
OSMesaContext createContext(OSMesaContext share);

// One vertex of the scene's vertex buffer.
struct GpuVertex {
  float p[3];
  float n[3];
  float uv[2];
  std::int32_t object;
};

}  // namespace render_internal

// The scene's objects in the share group: vertex and index buffers, textures, and the draw
// ranges and chunk bounds every renderer reads. Immutable once built.
struct RenderScene::Impl {
  bool textures = true;
  RenderStats stats;
  OSMesaContext context = nullptr;         // the share group's first context (upload only)
  std::vector<std::uint8_t> dummy_buffer;  // its default framebuffer (unused, 1x1)
  GLuint vbo = 0, ibo = 0;

  // Draw data: the index buffer is sorted by (material, chunk); each (material, chunk) range is
  // one entry. Chunks are spatial cells with tight bounds, culled per pass against the frustum.
  struct Range {
    int material;
    int chunk;
    GLsizei count;
    std::size_t offset_bytes;
    // Its simplified versions, lods[first_lod, first_lod + lod_count), finest first.
    int first_lod = 0;
    int lod_count = 0;
  };
  std::vector<Range> ranges;
  // A simplified version of a range (meshoptimizer, borders kept): its indices and
  // meshoptimizer's estimate of its error (distance from the full surface, normals weighed in:
  // simplifyRanges), in metres. A pass draws the coarsest level whose error is under its bound
  // at the chunk's distance from the camera.
  struct Lod {
    float error_m;
    GLsizei count;
    std::size_t offset_bytes;
  };
  std::vector<Lod> lods;
  std::vector<Eigen::AlignedBox3d> chunk_bounds;
  std::vector<Eigen::Vector4f> material_color;  // sRGB-encoded base colour
  std::vector<GLuint> material_texture;         // 0: none
  std::vector<int> material_kind;               // 0 flat colour, 1 textured, 2 alpha mask

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl();

  // render_upload.cpp.
  void upload(const Scene& scene);
  void simplifyRanges(const std::vector<render_internal::GpuVertex>& verts,
                      std::vector<std::uint32_t>& indices);
  GLuint loadTexture(const std::string& path, bool& has_alpha);
};

struct Renderer::Impl {
  RenderConfig config;
  RenderStats stats;
  std::shared_ptr<const RenderScene> scene_owner;
  const RenderScene::Impl* scene = nullptr;  // scene_owner's data
  OSMesaContext context = nullptr;
  std::vector<std::uint8_t> dummy_buffer;  // OSMesa's default framebuffer (unused, 1x1)
  GLuint vao = 0;
  // Shader programs by material kind: 0 flat colour, 1 textured, 2 textured with alpha mask.
  // Per context: uniforms are program state, so programs are not shared between threads.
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
  // Maps of the 36 views for the base heading they were built for (shared per process).
  std::shared_ptr<const std::vector<render_internal::CubeMaps>> view_maps;
  double view_maps_base = std::numeric_limits<double>::quiet_NaN();
  render_internal::CubeMaps scratch_maps;
  render_internal::CubeMaps equirect_maps;
  double equirect_base = std::numeric_limits<double>::quiet_NaN();
  std::vector<float> zfactor;  // z-depth / range, per pixel of a pinhole view

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  // Also runs when the constructor throws after creating the context.
  ~Impl();

  // render.cpp: the context, targets and the draw pass.
  void init(std::shared_ptr<const RenderScene> owner, const RenderConfig& cfg);
  void makeCurrent();
  void createTarget(Target& t, int w, int h);
  void deleteTarget(Target& t);
  void cullChunks(const render_internal::PassCamera& cam);
  void drawScene(const render_internal::PassCamera& cam);
  void beginPass(const Target& t, unsigned channels);
  void readBack(const Target& t, unsigned channels, std::uint8_t* rgb_out);
  void sizeView(ViewImage& out, int w, int h, unsigned channels) const;
  void renderPinhole(const CameraPose& pose, unsigned channels, ViewImage& out);
  // render_cubemap.cpp: the cube atlas and resampling from it.
  void renderCube(const Eigen::Vector3d& p_WC, unsigned channels);
  void buildViewMaps(double heading_rad, double elevation_rad, render_internal::CubeMaps& maps);
  void resample(const render_internal::CubeMaps& maps, int w, int h, unsigned channels,
                const float* zf, ViewImage& out);
};

}  // namespace navbridge::sim
