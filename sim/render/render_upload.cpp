// The scene's buffers for the renderer: vertices, the index buffer sorted by material and
// culling chunk, materials and their textures.

#include "sim/render/render.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "sim/render/render_internal.h"

namespace navbridge::sim {

namespace gl = render_internal::gl;

void RenderScene::Impl::upload(const Scene& scene) {
  // Vertices are duplicated where triangles of different objects share them (the object id is
  // a flat per-vertex attribute).
  using render_internal::GpuVertex;
  std::vector<GpuVertex> verts;
  verts.reserve(scene.vertices.size());
  std::vector<int> first_copy(scene.vertices.size(), -1);
  std::unordered_map<std::uint64_t, int> extra;
  auto vertexFor = [&](int v, int object) {
    int& first = first_copy[static_cast<std::size_t>(v)];
    auto make = [&] {
      GpuVertex g{};
      const Eigen::Vector3f& p = scene.vertices[static_cast<std::size_t>(v)];
      const Eigen::Vector3f n = scene.normals.empty() ? Eigen::Vector3f::UnitZ()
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
        (scene.vertices[tri[0]] + scene.vertices[tri[1]] + scene.vertices[tri[2]]).cast<double>() /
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
  simplifyRanges(verts, indices);

  // The element array binding is vertex-array state: a vertex array of this context holds it
  // while the buffers are filled (each renderer makes its own over the same buffers).
  GLuint upload_vao = 0;
  gl::GenVertexArrays(1, &upload_vao);
  gl::BindVertexArray(upload_vao);
  gl::GenBuffers(1, &vbo);
  gl::BindBuffer(GL_ARRAY_BUFFER, vbo);
  gl::BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(GpuVertex)),
                 verts.data(), GL_STATIC_DRAW);
  gl::GenBuffers(1, &ibo);
  gl::BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  gl::BufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)), indices.data(),
                 GL_STATIC_DRAW);
  // Materials and textures (one GL texture per distinct file).
  material_color.assign(static_cast<std::size_t>(n_materials), Eigen::Vector4f::Ones());
  material_texture.assign(static_cast<std::size_t>(n_materials), 0);
  material_kind.assign(static_cast<std::size_t>(n_materials), 0);
  struct Loaded {
    GLuint id;
    bool has_alpha;
  };
  std::map<std::string, Loaded> by_path;
  for (int m = 0; m < static_cast<int>(scene.materials.size()); ++m) {
    const Material& mat = scene.materials[static_cast<std::size_t>(m)];
    Eigen::Vector4f c = mat.base_color;
    for (int k = 0; k < 3; ++k) c[k] = std::pow(std::clamp(c[k], 0.0f, 1.0f), 1.0f / 2.2f);
    material_color[static_cast<std::size_t>(m)] = c;
    if (!textures || mat.base_color_texture.empty()) continue;
    auto it = by_path.find(mat.base_color_texture);
    if (it == by_path.end()) {
      Loaded t{0, false};
      t.id = loadTexture(mat.base_color_texture, t.has_alpha);
      it = by_path.emplace(mat.base_color_texture, t).first;
    }
    material_texture[static_cast<std::size_t>(m)] = it->second.id;
    if (it->second.id != 0) {
      material_kind[static_cast<std::size_t>(m)] = it->second.has_alpha ? 2 : 1;
    }
  }
  // Unbound, so that no context of the share group finds them bound here.
  gl::BindBuffer(GL_ARRAY_BUFFER, 0);
  gl::BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  gl::BindVertexArray(0);
  gl::DeleteVertexArrays(1, &upload_vao);
  gl::BindTexture(GL_TEXTURE_2D, 0);
}

// Levels of detail: each range simplified to errors of 1, 2, 4, ... 32 mm (its borders locked,
// so that neighbouring chunks and materials drawn at other levels meet without cracks), a level
// kept where it has at most 3/4 of the triangles of the one before; appended to `indices` after
// the full ranges. The error is measured on the vertices moved along their normals by
// kNormalWeight_m, so that it counts changes of the interpolated normals (the shading) too: a
// simplified smooth surface whose normals turn by 0.1 weighs as 5 mm of displacement.
void RenderScene::Impl::simplifyRanges(const std::vector<render_internal::GpuVertex>& verts,
                                       std::vector<std::uint32_t>& indices) {
  constexpr std::size_t kMinIndices = 3 * 64;
  constexpr int kLevels = 6;
  constexpr float kFinestError_m = 0.001f;
  constexpr float kNormalWeight_m = 0.05f;
  lods.clear();
  std::vector<int> local_of(verts.size(), -1);
  std::vector<std::uint32_t> global_of, local, simplified;
  std::vector<float> positions;
  for (Range& r : ranges) {
    r.first_lod = static_cast<int>(lods.size());
    r.lod_count = 0;
    const std::size_t n = static_cast<std::size_t>(r.count);
    if (n < kMinIndices) continue;
    // The range's own vertices, numbered from 0.
    const std::size_t first = r.offset_bytes / sizeof(std::uint32_t);
    global_of.clear();
    positions.clear();
    local.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t g = indices[first + k];
      int& l = local_of[g];
      if (l < 0) {
        l = static_cast<int>(global_of.size());
        global_of.push_back(g);
        for (int a = 0; a < 3; ++a) {
          positions.push_back(verts[g].p[a] + kNormalWeight_m * verts[g].n[a]);
        }
      }
      local[k] = static_cast<std::uint32_t>(l);
    }
    for (const std::uint32_t g : global_of) local_of[g] = -1;
    const std::size_t n_verts = global_of.size();
    const float scale = meshopt_simplifyScale(positions.data(), n_verts, 3 * sizeof(float));
    if (!(scale > 0.0f)) continue;
    std::size_t last = n;
    simplified.resize(n);
    for (int level = 0; level < kLevels; ++level) {
      const float target_m = kFinestError_m * static_cast<float>(1 << level);
      float error = 0.0f;
      const std::size_t m = meshopt_simplify(simplified.data(), local.data(), n, positions.data(),
                                             n_verts, 3 * sizeof(float), 0, target_m / scale,
                                             meshopt_SimplifyLockBorder, &error);
      if (4 * m > 3 * last) continue;
      lods.push_back(
          {error * scale, static_cast<GLsizei>(m), indices.size() * sizeof(std::uint32_t)});
      for (std::size_t k = 0; k < m; ++k) indices.push_back(global_of[simplified[k]]);
      ++r.lod_count;
      last = m;
    }
  }
}

GLuint RenderScene::Impl::loadTexture(const std::string& path, bool& has_alpha) {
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
  has_alpha = false;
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
  gl::TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, texels.cols, texels.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 texels.data);
  gl::GenerateMipmap(GL_TEXTURE_2D);
  gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
  gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  ++stats.textures_loaded;
  return tex;
}

}  // namespace navbridge::sim
