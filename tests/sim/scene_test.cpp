#include "sim/scene.h"

#include <assimp/scene.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <assimp/Exporter.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "sim/core/error.h"
#include "tests/common/test_data.h"

namespace navbridge::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class SceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("navbridge_scene_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }
  fs::path dir_;
};

std::string errorOf(const std::string& file, const SceneLoadOptions& options = {}) {
  try {
    loadScene(file, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The geometric (winding) normal of triangle t.
Eigen::Vector3d windingNormal(const Scene& s, std::size_t t) {
  const Eigen::Vector3i& tri = s.triangles[t];
  const Eigen::Vector3d a = s.vertices[static_cast<std::size_t>(tri[0])].cast<double>();
  const Eigen::Vector3d b = s.vertices[static_cast<std::size_t>(tri[1])].cast<double>();
  const Eigen::Vector3d c = s.vertices[static_cast<std::size_t>(tri[2])].cast<double>();
  return (b - a).cross(c - a).normalized();
}

void expectWellFormed(const Scene& s) {
  ASSERT_EQ(s.triangle_material.size(), s.triangles.size());
  ASSERT_EQ(s.triangle_object.size(), s.triangles.size());
  ASSERT_EQ(s.normals.size(), s.vertices.size());
  if (!s.uvs.empty()) {
    ASSERT_EQ(s.uvs.size(), s.vertices.size());
  }
  const int nv = static_cast<int>(s.vertices.size());
  for (const Eigen::Vector3i& t : s.triangles) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(t[k], 0);
      ASSERT_LT(t[k], nv);
    }
  }
  for (int m : s.triangle_material) {
    ASSERT_GE(m, 0);
    ASSERT_LT(m, static_cast<int>(s.materials.size()));
  }
  for (const Eigen::Vector3f& n : s.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
  for (const Eigen::Vector3f& v : s.vertices) ASSERT_TRUE(s.bounds.contains(v.cast<double>()));
}

// ---------------------------------------------------------------------------------------------
// Real scenes of ../shared/data/scenes (numbers from their SOURCE.md and preview_stats.json).

void expectBox(const Scene& s, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double tol) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(s.bounds.min()[k], lo[k], tol) << "min axis " << k << " of " << s.source;
    EXPECT_NEAR(s.bounds.max()[k], hi[k], tol) << "max axis " << k << " of " << s.source;
  }
}

TEST(SceneReal, SmallHouseGlbIsZUpAfterConversion) {
  NAVBRIDGE_REQUIRE_SCENES();
  const std::string file = testing::scenesDir() + "/aws_small_house/small_house.glb";
  const Scene s = loadScene(file, {UpAxis::kY, 1.0});
  expectWellFormed(s);
  EXPECT_EQ(s.triangleCount(), 145844u);
  // glb x [-9.5, 9.5], y [-0.0014, 3.0], z [-5.7, 5.7]  ->  W x, y = -z, z = y.
  expectBox(s, {-9.5, -5.7, -0.0014}, {9.5, 5.7, 3.0}, 1e-3);
  EXPECT_EQ(s.materials.size(), 85u);  // 84 of the file and assimp's default
  EXPECT_EQ(s.uvs.size(), s.vertices.size());
  for (int id : s.triangle_object) ASSERT_EQ(id, -1);
  int textured = 0;
  int present = 0;
  for (const Material& m : s.materials) {
    if (m.base_color_texture.empty()) continue;
    ++textured;
    EXPECT_TRUE(fs::path(m.base_color_texture).is_absolute()) << m.base_color_texture;
    EXPECT_THAT(m.base_color_texture, HasSubstr("/aws_small_house/textures/"));
    present += fs::exists(m.base_color_texture) ? 1 : 0;
  }
  EXPECT_GE(textured, 80);
  EXPECT_EQ(present, textured);
}

TEST(SceneReal, SmallHouseWithoutConversionIsYUp) {
  NAVBRIDGE_REQUIRE_SCENES();
  const Scene s = loadScene(testing::scenesDir() + "/aws_small_house/small_house.glb");
  expectBox(s, {-9.5, -0.0014, -5.7}, {9.5, 3.0, 5.7}, 1e-3);
}

TEST(SceneReal, WillowGarageGlb) {
  NAVBRIDGE_REQUIRE_SCENES();
  const Scene s =
      loadScene(testing::scenesDir() + "/gazebo_willowgarage/willowgarage.glb", {UpAxis::kY, 1.0});
  expectWellFormed(s);
  EXPECT_EQ(s.triangleCount(), 13839u);
  // glb x [0.017, 58.644], y [0, 2.845], z [-44.827, 3.794].
  expectBox(s, {0.017, -3.794, 0.0}, {58.644, 44.827, 2.845}, 1e-3);
  EXPECT_EQ(s.materials.size(), 22u);
  // The translucent glass keeps its alpha.
  bool glass = false;
  for (const Material& m : s.materials) {
    if (m.name == "Translucent_Glass_Gray_") {
      glass = true;
      EXPECT_NEAR(m.base_color[3], 0.252f, 1e-3f);
    }
  }
  EXPECT_TRUE(glass);
}

TEST(SceneReal, CollisionMeshes) {
  NAVBRIDGE_REQUIRE_SCENES();
  const std::string d = testing::scenesDir();
  const Scene house_obj = loadScene(d + "/aws_small_house/small_house_collision.obj", {UpAxis::kY});
  const Scene house_glb = loadScene(d + "/aws_small_house/small_house_collision.glb", {UpAxis::kY});
  const Scene willow_obj =
      loadScene(d + "/gazebo_willowgarage/willowgarage_collision.obj", {UpAxis::kY});
  const Scene willow_glb =
      loadScene(d + "/gazebo_willowgarage/willowgarage_collision.glb", {UpAxis::kY});
  expectWellFormed(house_obj);
  expectWellFormed(willow_obj);
  EXPECT_EQ(house_obj.triangleCount(), 4131u);
  EXPECT_EQ(house_glb.triangleCount(), 4131u);
  EXPECT_EQ(willow_obj.triangleCount(), 13348u);
  EXPECT_EQ(willow_glb.triangleCount(), 13348u);
  // The OBJ and the GLB are the same geometry (the OBJ rounds to 5 decimals).
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(house_obj.bounds.min()[k], house_glb.bounds.min()[k], 1e-4);
    EXPECT_NEAR(house_obj.bounds.max()[k], house_glb.bounds.max()[k], 1e-4);
    EXPECT_NEAR(willow_obj.bounds.min()[k], willow_glb.bounds.min()[k], 1e-4);
    EXPECT_NEAR(willow_obj.bounds.max()[k], willow_glb.bounds.max()[k], 1e-4);
  }
  // The house's collision mesh spans the visual house (SOURCE.md: 19.0 x 11.4 m, 3.0 m high)
  // and reaches 4 cm below the floor; the Willow Garage collision mesh ends at glb z = 0.85,
  // that is at W y = -0.85, and has the visual mesh's other extents.
  expectBox(house_obj, {-9.5, -5.7, -0.04}, {9.5, 5.7, 3.0}, 1e-3);
  expectBox(willow_obj, {0.017, -0.847, 0.0}, {58.644, 44.827, 2.845}, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Generated files.

// Two objects and a floor quad in a y-up OBJ, plus a line and a point that must be dropped.
constexpr const char* kObj = R"(mtllib rooms.mtl
v 0 0 0
v 1 0 0
v 1 0 -1
v 0 0 -1
v 0 1 0
v 1 1 0
v 0 1 -1
v 100 100 100
v 2 0 0
v 3 0 0
v 2 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
o structure:floor
usemtl grey
f 1/1 2/2 3/3 4/4
l 1 8
o object:3
usemtl red
f 1 2 6
f 1 6 5
o object:12
usemtl red
f 9 10 11
p 8
)";

constexpr const char* kMtl = R"(newmtl grey
Kd 0.5 0.5 0.5
newmtl red
Kd 1 0 0
d 0.5
map_Kd tex/red.png
)";

TEST_F(SceneTest, ObjObjectsMaterialsAndDroppedPrimitives) {
  write("rooms.mtl", kMtl);
  const std::string file = write("rooms.obj", kObj);
  const Scene s = loadScene(file);
  expectWellFormed(s);
  ASSERT_EQ(s.triangleCount(), 5u);  // the quad as 2, then 2 + 1
  std::multiset<int> ids(s.triangle_object.begin(), s.triangle_object.end());
  EXPECT_EQ(ids.count(-1), 2u);
  EXPECT_EQ(ids.count(3), 2u);
  EXPECT_EQ(ids.count(12), 1u);
  // The vertex that only the line and the point use is gone.
  EXPECT_NEAR(s.bounds.max().x(), 3.0, 1e-6);
  EXPECT_NEAR(s.bounds.max().y(), 1.0, 1e-6);
  EXPECT_NEAR(s.bounds.min().z(), -1.0, 1e-6);
  for (std::size_t t = 0; t < s.triangleCount(); ++t) {
    const Material& m = s.materials[static_cast<std::size_t>(s.triangle_material[t])];
    if (s.triangle_object[t] == -1) {
      EXPECT_EQ(m.name, "grey");
      EXPECT_TRUE(m.base_color.isApprox(Eigen::Vector4f(0.5f, 0.5f, 0.5f, 1.0f)));
      EXPECT_TRUE(m.base_color_texture.empty());
    } else {
      EXPECT_EQ(m.name, "red");
      EXPECT_TRUE(m.base_color.isApprox(Eigen::Vector4f(1.0f, 0.0f, 0.0f, 0.5f)));
      EXPECT_EQ(m.base_color_texture, (fs::absolute(dir_) / "tex" / "red.png").string());
    }
  }
  EXPECT_EQ(s.uvs.size(), s.vertices.size());
}

TEST_F(SceneTest, YUpConversionIsARotationAndScaleFollowsIt) {
  write("rooms.mtl", kMtl);
  const std::string file = write("rooms.obj", kObj);
  const Scene z = loadScene(file);
  const Scene y = loadScene(file, {UpAxis::kY, 2.0});
  ASSERT_EQ(z.vertices.size(), y.vertices.size());
  for (std::size_t i = 0; i < z.vertices.size(); ++i) {
    const Eigen::Vector3f& p = z.vertices[i];
    EXPECT_TRUE(y.vertices[i].isApprox(2.0f * Eigen::Vector3f(p.x(), -p.z(), p.y())));
  }
  // The floor quad is the file's y = 0 plane facing +y (up): in W it faces +z, so the winding
  // survives the conversion (a reflection would turn it down).
  int floors = 0;
  for (std::size_t t = 0; t < y.triangleCount(); ++t) {
    if (y.triangle_object[t] != -1) continue;
    ++floors;
    EXPECT_TRUE(windingNormal(y, t).isApprox(Eigen::Vector3d::UnitZ(), 1e-9));
    EXPECT_TRUE(windingNormal(z, t).isApprox(Eigen::Vector3d::UnitY(), 1e-9));
    // Normals computed from the winding (the OBJ has none) agree.
    const std::size_t v = static_cast<std::size_t>(y.triangles[t][0]);
    EXPECT_TRUE(y.normals[v].isApprox(Eigen::Vector3f::UnitZ(), 1e-5f));
  }
  EXPECT_EQ(floors, 2);
  EXPECT_NEAR(y.bounds.min().z(), 0.0, 1e-6);
  EXPECT_NEAR(y.bounds.max().z(), 2.0, 1e-6);
  EXPECT_NEAR(y.bounds.max().y(), 2.0, 1e-6);  // file z = -1 becomes W y = +1, times 2
  // The rotation keeps handedness.
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  EXPECT_DOUBLE_EQ(r.determinant(), 1.0);
}

TEST_F(SceneTest, AsciiPlyQuadAndTriangle) {
  const std::string file = write("mesh.ply", R"(ply
format ascii 1.0
element vertex 5
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
end_header
0 0 0
2 0 0
2 1 0
0 1 0
1 0.5 1
4 0 1 2 3
3 0 1 4
)");
  const Scene s = loadScene(file);
  expectWellFormed(s);
  EXPECT_EQ(s.triangleCount(), 3u);
  EXPECT_TRUE(s.uvs.empty());
  for (int id : s.triangle_object) EXPECT_EQ(id, -1);
  EXPECT_NEAR(s.bounds.max().x(), 2.0, 1e-6);
  EXPECT_NEAR(s.bounds.max().z(), 1.0, 1e-6);
  for (std::size_t t = 0; t < 2; ++t) {
    EXPECT_TRUE(windingNormal(s, t).isApprox(Eigen::Vector3d::UnitZ(), 1e-9));
  }
}

// ------------------------------------------------------------------------------------------
// GLB written through assimp's exporter, with a node hierarchy.

aiMesh* makeMesh(const char* name, const std::vector<aiVector3D>& v,
                 const std::vector<std::array<unsigned, 3>>& faces, unsigned material) {
  auto* m = new aiMesh();
  m->mName = aiString(name);
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mMaterialIndex = material;
  m->mNumVertices = static_cast<unsigned>(v.size());
  m->mVertices = new aiVector3D[v.size()];
  m->mNormals = new aiVector3D[v.size()];
  for (std::size_t i = 0; i < v.size(); ++i) {
    m->mVertices[i] = v[i];
    m->mNormals[i] = aiVector3D(0, 0, 1);  // the triangles below face +z
  }
  m->mNumFaces = static_cast<unsigned>(faces.size());
  m->mFaces = new aiFace[faces.size()];
  for (std::size_t f = 0; f < faces.size(); ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices = new unsigned[3]{faces[f][0], faces[f][1], faces[f][2]};
  }
  return m;
}

aiMaterial* makeMaterial(const char* name, float r, float g, float b) {
  auto* m = new aiMaterial();
  const aiString n(name);
  m->AddProperty(&n, AI_MATKEY_NAME);
  const aiColor4D c(r, g, b, 1.0f);
  m->AddProperty(&c, 1, AI_MATKEY_BASE_COLOR);
  m->AddProperty(&c, 1, AI_MATKEY_COLOR_DIFFUSE);
  return m;
}

aiNode* makeNode(const char* name, aiNode* parent, std::vector<unsigned> meshes,
                 const aiMatrix4x4& transform) {
  auto* n = new aiNode(name);
  n->mParent = parent;
  n->mTransformation = transform;
  n->mNumMeshes = static_cast<unsigned>(meshes.size());
  if (!meshes.empty()) {
    n->mMeshes = new unsigned[meshes.size()];
    for (std::size_t i = 0; i < meshes.size(); ++i) n->mMeshes[i] = meshes[i];
  }
  return n;
}

void setChildren(aiNode* parent, const std::vector<aiNode*>& children) {
  parent->mNumChildren = static_cast<unsigned>(children.size());
  parent->mChildren = new aiNode*[children.size()];
  for (std::size_t i = 0; i < children.size(); ++i) parent->mChildren[i] = children[i];
}

aiMatrix4x4 translation(float x, float y, float z) {
  aiMatrix4x4 m;
  aiMatrix4x4::Translation(aiVector3D(x, y, z), m);
  return m;
}

// A unit triangle in the file's x-y plane, facing +z (counter-clockwise seen from +z).
const std::vector<aiVector3D> kTri = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};

// Root (translated by (1, 2, 3)) with children:
//   chair:    mesh 0 "object:7", rotated 90 degrees about the file's +y
//   object:9  mesh 1 "plain" (the node names the object), translated by (0, 0, 5)
//   mirror:   mesh 2 "structure:wall", mirrored x -> -x
//   twice_a, twice_b: mesh 0 again (instancing), translated by (10, 0, 0) and (20, 0, 0)
//   parts:    meshes 3 and 4, both "object:12" (merged by the exporter into two primitives)
void writeHierarchyGlb(const std::string& path) {
  aiScene scene;
  scene.mNumMaterials = 2;
  scene.mMaterials = new aiMaterial* [2] {
    makeMaterial("red", 1.0f, 0.0f, 0.0f), makeMaterial("blue", 0.0f, 0.0f, 1.0f)
  };
  scene.mNumMeshes = 5;
  scene.mMeshes = new aiMesh* [5] {
    makeMesh("object:7", kTri, {{0, 1, 2}}, 0), makeMesh("plain", kTri, {{0, 1, 2}}, 1),
        makeMesh("structure:wall", kTri, {{0, 1, 2}}, 1),
        makeMesh("object:12", kTri, {{0, 1, 2}}, 0), makeMesh("object:12", kTri, {{0, 1, 2}}, 1)
  };
  scene.mRootNode = makeNode("root", nullptr, {}, translation(1, 2, 3));
  aiMatrix4x4 rot;
  aiMatrix4x4::RotationY(static_cast<float>(M_PI / 2), rot);
  aiMatrix4x4 mirror;
  mirror.a1 = -1.0f;
  setChildren(scene.mRootNode, {makeNode("chair", scene.mRootNode, {0}, rot),
                                makeNode("object:9", scene.mRootNode, {1}, translation(0, 0, 5)),
                                makeNode("mirror", scene.mRootNode, {2}, mirror),
                                makeNode("twice_a", scene.mRootNode, {0}, translation(10, 0, 0)),
                                makeNode("twice_b", scene.mRootNode, {0}, translation(20, 0, 0)),
                                makeNode("parts", scene.mRootNode, {3, 4}, aiMatrix4x4())});
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(&scene, "glb2", path), aiReturn_SUCCESS) << exporter.GetErrorString();
}

// Triangle indices of object `id`, in load order.
std::vector<std::size_t> trianglesOf(const Scene& s, int id) {
  std::vector<std::size_t> out;
  for (std::size_t t = 0; t < s.triangleCount(); ++t) {
    if (s.triangle_object[t] == id) out.push_back(t);
  }
  return out;
}

Eigen::Vector3d corner(const Scene& s, std::size_t t, int k) {
  return s.vertices[static_cast<std::size_t>(s.triangles[t][k])].cast<double>();
}

TEST_F(SceneTest, GlbNodeTransformsObjectIdsAndMaterials) {
  const std::string file = path("hierarchy.glb");
  writeHierarchyGlb(file);
  const double scale = 0.5;
  const Scene s = loadScene(file, {UpAxis::kY, scale});
  expectWellFormed(s);
  ASSERT_EQ(s.triangleCount(), 7u);

  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const auto toW = [&](const Eigen::Vector3d& p_file) {
    return Eigen::Vector3d(scale * R * p_file);
  };
  const Eigen::Vector3d root(1, 2, 3);

  // object:7 three times: under "chair" (rotated: file (x, y, z) -> (z, y, -x)) and twice
  // translated.
  const auto seven = trianglesOf(s, 7);
  ASSERT_EQ(seven.size(), 3u);
  EXPECT_TRUE(corner(s, seven[0], 1).isApprox(toW(root + Eigen::Vector3d(0, 0, -1)), 1e-6));
  EXPECT_TRUE(corner(s, seven[0], 2).isApprox(toW(root + Eigen::Vector3d(0, 1, 0)), 1e-6));
  EXPECT_TRUE(corner(s, seven[1], 1).isApprox(toW(root + Eigen::Vector3d(11, 0, 0)), 1e-6));
  EXPECT_TRUE(corner(s, seven[2], 1).isApprox(toW(root + Eigen::Vector3d(21, 0, 0)), 1e-6));
  EXPECT_EQ(s.materials[static_cast<std::size_t>(s.triangle_material[seven[0]])].name, "red");
  EXPECT_TRUE(
      s.materials[static_cast<std::size_t>(s.triangle_material[seven[0]])].base_color.isApprox(
          Eigen::Vector4f(1, 0, 0, 1)));

  // The node "object:9" names the object of its unnamed mesh.
  const auto nine = trianglesOf(s, 9);
  ASSERT_EQ(nine.size(), 1u);
  EXPECT_TRUE(corner(s, nine[0], 0).isApprox(toW(root + Eigen::Vector3d(0, 0, 5)), 1e-6));
  EXPECT_TRUE(
      s.materials[static_cast<std::size_t>(s.triangle_material[nine[0]])].base_color.isApprox(
          Eigen::Vector4f(0, 0, 1, 1)));

  // Two primitives of one glTF mesh ("object:12-0", "object:12-1") keep the id.
  EXPECT_EQ(trianglesOf(s, 12).size(), 2u);

  // The mirrored wall is structure (-1); its winding is reversed so that the front face still
  // points where the file's normal points. The file normal is +z (W: -y); mirroring x keeps it.
  const auto wall = trianglesOf(s, -1);
  ASSERT_EQ(wall.size(), 1u);
  EXPECT_TRUE(corner(s, wall[0], 0).isApprox(toW(root), 1e-6));
  EXPECT_TRUE(windingNormal(s, wall[0]).isApprox(-Eigen::Vector3d::UnitY(), 1e-6));
  // Unmirrored triangles face where their file normal says, too.
  for (std::size_t t = 0; t < s.triangleCount(); ++t) {
    const std::size_t v = static_cast<std::size_t>(s.triangles[t][0]);
    EXPECT_GT(windingNormal(s, t).dot(s.normals[v].cast<double>()), 0.999) << "triangle " << t;
  }
}

TEST_F(SceneTest, SameFileSameScene) {
  const std::string file = path("hierarchy.glb");
  writeHierarchyGlb(file);
  const Scene a = loadScene(file, {UpAxis::kY, 1.0});
  const Scene b = loadScene(file, {UpAxis::kY, 1.0});
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.triangle_object, b.triangle_object);
}

// A hand-written glTF (text) with a node translation, a base colour factor and a
// percent-encoded texture URI.
constexpr const char* kGltf = R"({
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0, "translation": [0, 0, -2]}],
  "meshes": [{"name": "object:5", "primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
  "materials": [{"name": "painted",
                 "pbrMetallicRoughness": {"baseColorFactor": [0.25, 0.5, 0.75, 1.0],
                                          "baseColorTexture": {"index": 0}}}],
  "textures": [{"source": 0}],
  "images": [{"uri": "tex%20dir/my%20tex.png"}],
  "buffers": [{"byteLength": 36,
               "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]}]
}
)";

TEST_F(SceneTest, GltfTextTexturePathsAndBaseColour) {
  const std::string file = write("scene.gltf", kGltf);
  fs::create_directories(dir_ / "tex dir");
  write("tex dir/my tex.png", "not really a png");
  const Scene s = loadScene(file, {UpAxis::kY, 1.0});
  expectWellFormed(s);
  ASSERT_EQ(s.triangleCount(), 1u);
  EXPECT_EQ(s.triangle_object[0], 5);
  // File (0, 1, 0) + (0, 0, -2) = (0, 1, -2) -> W (0, 2, 1).
  EXPECT_TRUE(corner(s, 0, 2).isApprox(Eigen::Vector3d(0, 2, 1), 1e-6));
  const Material& m = s.materials[static_cast<std::size_t>(s.triangle_material[0])];
  EXPECT_EQ(m.name, "painted");
  EXPECT_TRUE(m.base_color.isApprox(Eigen::Vector4f(0.25f, 0.5f, 0.75f, 1.0f)));
  EXPECT_EQ(m.base_color_texture, (fs::absolute(dir_) / "tex dir" / "my tex.png").string());
}

// ------------------------------------------------------------------------------------------
// Bad input.

TEST_F(SceneTest, MissingFile) {
  const std::string file = path("nope.glb");
  EXPECT_EQ(errorOf(file), file + ": cannot open mesh file");
}

TEST_F(SceneTest, NoTriangles) {
  const std::string file = write("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\np 1\n");
  EXPECT_THAT(errorOf(file), HasSubstr(file + ": no triangles"));
  const std::string ply = write("points.ply", R"(ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
end_header
0 0 0
1 0 0
0 1 0
)");
  EXPECT_THAT(errorOf(ply), HasSubstr(ply + ": no triangles"));
}

TEST_F(SceneTest, NonFiniteVertices) {
  const std::string file = write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string e = errorOf(file);
  EXPECT_THAT(e, HasSubstr(file + ": mesh 0"));
  EXPECT_THAT(e, HasSubstr("vertex 1: non-finite position (nan, 0, 0)"));
  // Finite in the file, infinite in W.
  const std::string big = write("big.obj", "v 0 0 0\nv 3e38 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_THAT(errorOf(big, {UpAxis::kZ, 10.0}), HasSubstr("non-finite position"));
}

TEST_F(SceneTest, BadScaleAndUpAxis) {
  write("rooms.mtl", kMtl);
  const std::string file = write("rooms.obj", kObj);
  EXPECT_EQ(errorOf(file, {UpAxis::kZ, 0.0}),
            file + ": scale: expected a finite number > 0, got 0");
  EXPECT_THAT(errorOf(file, {UpAxis::kZ, std::nan("")}), HasSubstr(file + ": scale: "));
  try {
    parseUpAxis("x", "world.yaml", "up_axis");
    FAIL() << "x accepted as an up axis";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "world.yaml: up_axis: expected z or y, got x");
  }
  EXPECT_EQ(parseUpAxis("y", "a", "b"), UpAxis::kY);
  EXPECT_EQ(parseUpAxis("z", "a", "b"), UpAxis::kZ);
  EXPECT_STREQ(upAxisName(UpAxis::kY), "y");
}

TEST_F(SceneTest, UnreadableAndMalformedFiles) {
  const std::string garbage = write("garbage.glb", "glTF this is not a binary glTF file");
  EXPECT_THAT(errorOf(garbage), HasSubstr(garbage + ": cannot read mesh"));
  const std::string unknown = write("mesh.xyz123", "hello");
  EXPECT_THAT(errorOf(unknown), HasSubstr(unknown + ": cannot read mesh"));
  const std::string bad_id = write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\no object:abc\nf 1 2 3\n");
  EXPECT_THAT(errorOf(bad_id),
              HasSubstr("expected \"object:<id>\" with a non-negative integer id, got "
                        "\"object:abc\""));
  EXPECT_THAT(errorOf(path("")), HasSubstr("cannot open mesh file"));  // a folder
}

}  // namespace
}  // namespace navbridge::sim
