#include "sim/scene.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string_view>
#include <system_error>
#include <utility>

#include "sim/core/error.h"

namespace navbridge::sim {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kObjectPrefix = "object:";
constexpr std::string_view kStructurePrefix = "structure:";

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.compare(0, prefix.size(), prefix) == 0;
}

bool allDigits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// The id of an "object:<id>" name, also accepting the "-<primitive>" suffix that assimp's glTF
// importer appends when one glTF mesh has several primitives. `field` says where the name is,
// for the error.
int parseObjectName(std::string_view name, const std::string& path, const std::string& field) {
  const std::string_view rest = name.substr(kObjectPrefix.size());
  const std::string_view digits = rest.substr(0, rest.find('-'));
  const std::string_view suffix = rest.substr(digits.size());
  int id = -1;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), id);
  const bool ok = allDigits(digits) && ec == std::errc() && end == digits.data() + digits.size() &&
                  (suffix.empty() || allDigits(suffix.substr(1)));
  if (!ok) {
    throw InputError(path, field,
                     fmt::format("expected \"object:<id>\" with a non-negative integer id, got "
                                 "\"{}\"",
                                 name));
  }
  return id;
}

// Object id of a mesh: its own name decides when it follows the naming convention, else the name
// of the node that holds it.
int objectIdOf(const aiMesh& mesh, unsigned mesh_index, const aiNode& node,
               const std::string& path) {
  const std::string_view mesh_name(mesh.mName.C_Str());
  if (startsWith(mesh_name, kObjectPrefix)) {
    return parseObjectName(mesh_name, path, fmt::format("mesh {}", mesh_index));
  }
  if (startsWith(mesh_name, kStructurePrefix)) return -1;
  const std::string_view node_name(node.mName.C_Str());
  if (startsWith(node_name, kObjectPrefix)) {
    return parseObjectName(node_name, path, fmt::format("node \"{}\"", node_name));
  }
  return -1;
}

Eigen::Matrix4d toEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

// The change from the file's frame to W, without the scale.
Eigen::Matrix3d axisChange(UpAxis axis) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  if (axis == UpAxis::kY) {
    // (x, y, z) -> (x, -z, y): +90 degrees about +x, determinant +1.
    r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  }
  return r;
}

std::string percentDecode(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      unsigned value = 0;  // unsigned: from_chars then takes no sign
      const auto [end, ec] = std::from_chars(s.data() + i + 1, s.data() + i + 3, value, 16);
      if (ec == std::errc() && end == s.data() + i + 3) {
        out.push_back(static_cast<char>(value));
        i += 2;
        continue;
      }
    }
    out.push_back(s[i]);
  }
  return out;
}

std::string resolveTexture(const std::string& texture, const fs::path& mesh_dir, bool gltf) {
  if (texture.empty() || texture[0] == '*') return "";  // none, or embedded in the file
  std::string text = texture;
  std::replace(text.begin(), text.end(), '\\', '/');  // MTL files written on Windows
  const auto resolve = [&](const std::string& t) {
    fs::path p(t);
    if (p.is_relative()) p = mesh_dir / p;
    return p.lexically_normal();
  };
  fs::path p = resolve(text);
  if (gltf && text.find('%') != std::string::npos) {
    // glTF URIs are percent-encoded (assimp passes them on as written); the literal name wins
    // only when such a file exists.
    std::error_code ec;
    if (!fs::exists(p, ec)) p = resolve(percentDecode(text));
  }
  return p.string();
}

float clamp01(float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 1.0f; }

Material convertMaterial(const aiMaterial& m, const fs::path& mesh_dir, bool gltf) {
  Material out;
  out.name = m.GetName().C_Str();
  aiColor4D c(1.0f, 1.0f, 1.0f, 1.0f);
  if (m.Get(AI_MATKEY_BASE_COLOR, c) != AI_SUCCESS) {
    c = aiColor4D(1.0f, 1.0f, 1.0f, 1.0f);
    m.Get(AI_MATKEY_COLOR_DIFFUSE, c);
    float opacity = 1.0f;
    if (m.Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS) c.a = opacity;
  }
  out.base_color = Eigen::Vector4f(clamp01(c.r), clamp01(c.g), clamp01(c.b), clamp01(c.a));
  aiString tex;
  if (m.GetTexture(aiTextureType_BASE_COLOR, 0, &tex) == AI_SUCCESS ||
      m.GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS) {
    out.base_color_texture = resolveTexture(tex.C_Str(), mesh_dir, gltf);
  }
  return out;
}

// One placement of a mesh: the mesh, the node that holds it, and the node's transform to W
// (axis change and scale included).
struct Placement {
  unsigned mesh_index;
  const aiNode* node;
  Eigen::Matrix4d X_WM;
};

std::vector<Placement> collectPlacements(const aiScene& scene, const Eigen::Matrix4d& X_WF) {
  std::vector<Placement> out;
  // Depth first, children in file order, without recursion (files may nest deeply).
  std::vector<std::pair<const aiNode*, Eigen::Matrix4d>> stack;
  stack.emplace_back(scene.mRootNode, X_WF * toEigen(scene.mRootNode->mTransformation));
  while (!stack.empty()) {
    auto [node, X_WN] = std::move(stack.back());
    stack.pop_back();
    for (unsigned i = 0; i < node->mNumMeshes; ++i) out.push_back({node->mMeshes[i], node, X_WN});
    for (unsigned i = node->mNumChildren; i-- > 0;) {
      const aiNode* child = node->mChildren[i];
      stack.emplace_back(child, X_WN * toEigen(child->mTransformation));
    }
  }
  return out;
}

// Adds the area-weighted triangle normals of triangles [first_tri, end) to the vertices they use
// and normalises vertices [first_vertex, end) where `replace` says so (all when it is empty).
void computeNormals(Scene& s, std::size_t first_vertex, std::size_t first_tri,
                    const std::vector<bool>& replace) {
  const std::size_t n = s.vertices.size() - first_vertex;
  std::vector<Eigen::Vector3d> acc(n, Eigen::Vector3d::Zero());
  for (std::size_t t = first_tri; t < s.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = s.triangles[t];
    const Eigen::Vector3d a = s.vertices[static_cast<std::size_t>(tri[0])].cast<double>();
    const Eigen::Vector3d b = s.vertices[static_cast<std::size_t>(tri[1])].cast<double>();
    const Eigen::Vector3d c = s.vertices[static_cast<std::size_t>(tri[2])].cast<double>();
    const Eigen::Vector3d area_normal = (b - a).cross(c - a);  // twice the area, along the normal
    for (int k = 0; k < 3; ++k) acc[static_cast<std::size_t>(tri[k]) - first_vertex] += area_normal;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!replace.empty() && !replace[i]) continue;
    const double len = acc[i].norm();
    s.normals[first_vertex + i] =
        len > 0.0 ? Eigen::Vector3f((acc[i] / len).cast<float>()) : Eigen::Vector3f::UnitZ();
  }
}

void appendPlacement(Scene& s, const aiScene& scene, const Placement& pl, bool with_uvs,
                     const std::string& path) {
  const aiMesh& mesh = *scene.mMeshes[pl.mesh_index];
  const std::string where = fmt::format("mesh {} \"{}\"", pl.mesh_index, mesh.mName.C_Str());
  if (mesh.mMaterialIndex >= scene.mNumMaterials) {
    throw InputError(path, where,
                     fmt::format("material index {} out of range for {} materials",
                                 mesh.mMaterialIndex, scene.mNumMaterials));
  }
  const int object_id = objectIdOf(mesh, pl.mesh_index, *pl.node, path);

  // Vertices that triangles use; a mesh of triangles only keeps all of them.
  const unsigned nv = mesh.mNumVertices;
  const bool only_triangles = mesh.mPrimitiveTypes == aiPrimitiveType_TRIANGLE;
  std::vector<int> remap;
  if (!only_triangles) remap.assign(nv, -1);
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    const aiFace& face = mesh.mFaces[f];
    if (face.mNumIndices != 3) continue;
    for (unsigned k = 0; k < 3; ++k) {
      if (face.mIndices[k] >= nv) {
        throw InputError(
            path, fmt::format("{}, face {}", where, f),
            fmt::format("vertex index {} out of range for {} vertices", face.mIndices[k], nv));
      }
      if (!only_triangles) remap[face.mIndices[k]] = 0;
    }
  }
  const std::size_t base = s.vertices.size();
  if (!only_triangles) {
    int next = 0;
    for (int& r : remap) r = r < 0 ? -1 : next++;
  }

  const Eigen::Matrix3d L = pl.X_WM.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = pl.X_WM.topRightCorner<3, 1>();
  const double det = L.determinant();
  const bool mirrored = det < 0.0;
  const bool use_file_normals = mesh.HasNormals() && std::isfinite(det) && det != 0.0;
  const Eigen::Matrix3d N =
      use_file_normals ? Eigen::Matrix3d(L.inverse().transpose()) : Eigen::Matrix3d::Identity();
  const bool mesh_uvs = with_uvs && mesh.HasTextureCoords(0);
  std::vector<bool> bad_normal;
  bool any_bad_normal = false;

  for (unsigned i = 0; i < nv; ++i) {
    if (!only_triangles && remap[i] < 0) continue;
    const aiVector3D& v = mesh.mVertices[i];
    const Eigen::Vector3d p = L * Eigen::Vector3d(v.x, v.y, v.z) + t;
    const Eigen::Vector3f pf = p.cast<float>();
    if (!pf.allFinite()) {
      throw InputError(path, fmt::format("{}, vertex {}", where, i),
                       fmt::format("non-finite position ({:.17g}, {:.17g}, {:.17g}) in the file, "
                                   "({:.17g}, {:.17g}, {:.17g}) in W",
                                   v.x, v.y, v.z, p.x(), p.y(), p.z()));
    }
    s.vertices.push_back(pf);
    s.bounds.extend(pf.cast<double>());
    Eigen::Vector3f n = Eigen::Vector3f::UnitZ();
    bool bad = !use_file_normals;
    if (use_file_normals) {
      const aiVector3D& fn = mesh.mNormals[i];
      const Eigen::Vector3d nw = N * Eigen::Vector3d(fn.x, fn.y, fn.z);
      const double len = nw.norm();
      bad = !(std::isfinite(len) && len > 0.0);
      if (!bad) n = (nw / len).cast<float>();
    }
    s.normals.push_back(n);
    if (bad && !any_bad_normal) {
      any_bad_normal = true;
      bad_normal.assign(s.vertices.size() - 1 - base, false);
    }
    if (any_bad_normal) bad_normal.push_back(bad);
    if (with_uvs) {
      s.uvs.push_back(
          mesh_uvs ? Eigen::Vector2f(mesh.mTextureCoords[0][i].x, mesh.mTextureCoords[0][i].y)
                   : Eigen::Vector2f::Zero());
    }
  }

  const std::size_t first_tri = s.triangles.size();
  const int material = static_cast<int>(mesh.mMaterialIndex);
  const int ibase = static_cast<int>(base);
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    const aiFace& face = mesh.mFaces[f];
    if (face.mNumIndices != 3) continue;
    int ix[3];
    for (int k = 0; k < 3; ++k) {
      const unsigned src = face.mIndices[k];
      ix[k] = ibase + (only_triangles ? static_cast<int>(src) : remap[src]);
    }
    if (mirrored) std::swap(ix[1], ix[2]);
    s.triangles.emplace_back(ix[0], ix[1], ix[2]);
    s.triangle_material.push_back(material);
    s.triangle_object.push_back(object_id);
  }
  if (any_bad_normal) {
    computeNormals(s, base, first_tri, use_file_normals ? bad_normal : std::vector<bool>());
  }
}

}  // namespace

UpAxis parseUpAxis(const std::string& text, const std::string& source, const std::string& field) {
  if (text == "z") return UpAxis::kZ;
  if (text == "y") return UpAxis::kY;
  throw InputError(source, field, "expected z or y, got " + text);
}

const char* upAxisName(UpAxis axis) { return axis == UpAxis::kY ? "y" : "z"; }

Scene loadScene(const std::string& path, const SceneLoadOptions& options) {
  if (!(std::isfinite(options.scale) && options.scale > 0.0)) {
    throw InputError(path, "scale",
                     fmt::format("expected a finite number > 0, got {:.17g}", options.scale));
  }
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path, "", "cannot open mesh file");

  // Only triangulation: the files navbridge reads are indexed already, and joining identical
  // vertices would cost several times the import (measured in bench/scene_bench.cpp).
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw InputError(path, "", fmt::format("cannot read mesh: {}", importer.GetErrorString()));
  }

  const Eigen::Matrix3d R = axisChange(options.up_axis);
  Eigen::Matrix4d X_WF = Eigen::Matrix4d::Identity();
  X_WF.topLeftCorner<3, 3>() = options.scale * R;
  std::vector<Placement> placements = collectPlacements(*scene, X_WF);

  std::size_t vertex_total = 0;
  std::size_t face_total = 0;
  bool with_uvs = false;
  for (const Placement& pl : placements) {
    if (pl.mesh_index >= scene->mNumMeshes) {
      throw InputError(path, fmt::format("node \"{}\"", pl.node->mName.C_Str()),
                       fmt::format("mesh index {} out of range for {} meshes", pl.mesh_index,
                                   scene->mNumMeshes));
    }
    const aiMesh& mesh = *scene->mMeshes[pl.mesh_index];
    if (!(mesh.mPrimitiveTypes & (aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON))) continue;
    vertex_total += mesh.mNumVertices;
    face_total += mesh.mNumFaces;
    with_uvs = with_uvs || mesh.HasTextureCoords(0);
  }
  if (vertex_total > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw InputError(path, "", fmt::format("too many vertices ({})", vertex_total));
  }

  Scene s;
  s.source = path;
  const fs::path mesh_dir = fs::absolute(fs::path(path), ec).parent_path();
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const bool gltf = ext == ".gltf" || ext == ".glb";
  s.materials.reserve(scene->mNumMaterials);
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    s.materials.push_back(convertMaterial(*scene->mMaterials[i], mesh_dir, gltf));
  }
  s.vertices.reserve(vertex_total);
  s.normals.reserve(vertex_total);
  if (with_uvs) s.uvs.reserve(vertex_total);
  s.triangles.reserve(face_total);
  s.triangle_material.reserve(face_total);
  s.triangle_object.reserve(face_total);

  for (const Placement& pl : placements) {
    const aiMesh& mesh = *scene->mMeshes[pl.mesh_index];
    if (!(mesh.mPrimitiveTypes & (aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON))) continue;
    appendPlacement(s, *scene, pl, with_uvs, path);
  }
  if (s.triangles.empty()) {
    throw InputError(path, "", "no triangles (the file holds only points, lines or nothing)");
  }
  return s;
}

}  // namespace navbridge::sim
