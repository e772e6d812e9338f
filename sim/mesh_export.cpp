#include "sim/mesh_export.h"

#include <assimp/material.h>
#include <assimp/mesh.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>

#include <fstream>
#include <memory>
#include <stdexcept>

#include "sim/core/error.h"

namespace navbridge::sim {
namespace {

aiString toAiString(const std::string& s) {
  aiString out;
  out.Set(s);
  return out;
}

// Builds an aiScene that owns copies of the model's data. The root node holds one child node per
// mesh, so that assimp's glTF exporter keeps every mesh separate (it merges meshes that share a
// node into one glTF mesh).
std::unique_ptr<aiScene> buildScene(const MeshModel& model) {
  NAVBRIDGE_CHECK(!model.meshes.empty(), "encodeGlb: the model has no meshes");
  NAVBRIDGE_CHECK(!model.materials.empty(), "encodeGlb: the model has no materials");
  auto scene = std::make_unique<aiScene>();

  scene->mNumMaterials = static_cast<unsigned>(model.materials.size());
  scene->mMaterials = new aiMaterial*[model.materials.size()];
  for (std::size_t i = 0; i < model.materials.size(); ++i) {
    const MeshMaterial& m = model.materials[i];
    auto* mat = new aiMaterial();
    const aiString name = toAiString(m.name);
    mat->AddProperty(&name, AI_MATKEY_NAME);
    const aiColor4D colour(m.base_color.x(), m.base_color.y(), m.base_color.z(), m.base_color.w());
    mat->AddProperty(&colour, 1, AI_MATKEY_BASE_COLOR);
    mat->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
    const float metallic = 0.0f;
    const float roughness = 0.9f;
    mat->AddProperty(&metallic, 1, AI_MATKEY_METALLIC_FACTOR);
    mat->AddProperty(&roughness, 1, AI_MATKEY_ROUGHNESS_FACTOR);
    scene->mMaterials[i] = mat;
  }

  const std::size_t n = model.meshes.size();
  scene->mNumMeshes = static_cast<unsigned>(n);
  scene->mMeshes = new aiMesh*[n];
  scene->mRootNode = new aiNode("root");
  scene->mRootNode->mNumChildren = static_cast<unsigned>(n);
  scene->mRootNode->mChildren = new aiNode*[n];
  for (std::size_t i = 0; i < n; ++i) {
    const NamedMesh& src = model.meshes[i];
    NAVBRIDGE_CHECK(!src.triangles.empty(), "encodeGlb: mesh '" + src.name + "' has no triangles");
    NAVBRIDGE_CHECK(src.material >= 0 && src.material < static_cast<int>(model.materials.size()),
                    "encodeGlb: mesh '" + src.name + "' has an out-of-range material");
    NAVBRIDGE_CHECK(src.normals.empty() || src.normals.size() == src.vertices.size(),
                    "encodeGlb: mesh '" + src.name + "' has a normal count unlike its vertices");
    auto* mesh = new aiMesh();
    mesh->mName = toAiString(src.name);
    mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    mesh->mMaterialIndex = static_cast<unsigned>(src.material);
    const std::size_t nv = src.vertices.size();
    mesh->mNumVertices = static_cast<unsigned>(nv);
    mesh->mVertices = new aiVector3D[nv];
    for (std::size_t v = 0; v < nv; ++v) {
      mesh->mVertices[v] =
          aiVector3D(src.vertices[v].x(), src.vertices[v].y(), src.vertices[v].z());
    }
    if (!src.normals.empty()) {
      mesh->mNormals = new aiVector3D[nv];
      for (std::size_t v = 0; v < nv; ++v) {
        mesh->mNormals[v] = aiVector3D(src.normals[v].x(), src.normals[v].y(), src.normals[v].z());
      }
    }
    mesh->mNumFaces = static_cast<unsigned>(src.triangles.size());
    mesh->mFaces = new aiFace[src.triangles.size()];
    for (std::size_t f = 0; f < src.triangles.size(); ++f) {
      const Eigen::Vector3i& t = src.triangles[f];
      for (int k = 0; k < 3; ++k) {
        NAVBRIDGE_CHECK(t[k] >= 0 && t[k] < static_cast<int>(nv),
                        "encodeGlb: mesh '" + src.name + "' has an out-of-range vertex index");
      }
      aiFace& face = mesh->mFaces[f];
      face.mNumIndices = 3;
      face.mIndices = new unsigned[3]{static_cast<unsigned>(t[0]), static_cast<unsigned>(t[1]),
                                      static_cast<unsigned>(t[2])};
    }
    scene->mMeshes[i] = mesh;

    auto* node = new aiNode(src.name);
    node->mParent = scene->mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{static_cast<unsigned>(i)};
    scene->mRootNode->mChildren[i] = node;
  }
  return scene;
}

}  // namespace

std::string encodeGlb(const MeshModel& model) {
  const std::unique_ptr<aiScene> scene = buildScene(model);
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), "glb2", 0u);
  if (blob == nullptr) {
    throw std::runtime_error(std::string("assimp GLB export failed: ") + exporter.GetErrorString());
  }
  return std::string(static_cast<const char*>(blob->data), blob->size);
}

void writeGlb(const MeshModel& model, const std::string& path) {
  const std::string bytes = encodeGlb(model);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot open the file for writing");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw InputError(path, "", "cannot write the file");
}

}  // namespace navbridge::sim
