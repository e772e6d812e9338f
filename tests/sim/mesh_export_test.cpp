// Writing meshes as GLB (sim/mesh_export.h): what loadScene reads back (names as object ids,
// coordinates unchanged, materials' colours), the same bytes for the same model, and the
// errors.

#include "sim/mesh_export.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/scene.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::sim {
namespace {

using Eigen::Vector3f;
using Eigen::Vector3i;

// A unit quad at height z, facing up, as two triangles.
NamedMesh quad(const std::string& name, float x0, float y0, float z, int material,
               bool with_normals) {
  NamedMesh m;
  m.name = name;
  m.vertices = {{x0, y0, z}, {x0 + 1, y0, z}, {x0 + 1, y0 + 1, z}, {x0, y0 + 1, z}};
  if (with_normals) m.normals.assign(4, Vector3f::UnitZ());
  m.triangles = {Vector3i(0, 1, 2), Vector3i(0, 2, 3)};
  m.material = material;
  return m;
}

MeshModel model() {
  MeshModel m;
  m.materials = {{"structure/floor", {0.5f, 0.5f, 0.5f, 1.0f}},
                 {"chair/red", {0.8f, 0.1f, 0.1f, 1.0f}}};
  m.meshes = {quad("structure:floor", 0, 0, 0, 0, true), quad("object:7", 2, 3, 0.5f, 1, true),
              quad("object:12", -4, -1, 1.25f, 1, false)};
  return m;
}

class MeshExport : public testing::TempDirTest {};

TEST_F(MeshExport, LoadSceneReadsBackTheMeshesTheirIdsAndColours) {
  writeGlb(model(), path("m.glb"));
  const Scene s = loadScene(path("m.glb"));  // z up, as written
  EXPECT_EQ(s.triangleCount(), 6u);
  EXPECT_TRUE(s.bounds.min().isApprox(Eigen::Vector3d(-4, -1, 0)));
  EXPECT_TRUE(s.bounds.max().isApprox(Eigen::Vector3d(3, 4, 1.25)));
  // Each mesh keeps its own name, so its triangles keep its object id.
  std::map<int, int> triangles_of;
  std::map<int, float> height_of;
  for (std::size_t t = 0; t < s.triangleCount(); ++t) {
    const int id = s.triangle_object[t];
    ++triangles_of[id];
    height_of[id] = s.vertices[static_cast<std::size_t>(s.triangles[t][0])].z();
    // Counter-clockwise seen from above: the face normal points up.
    const Vector3f a = s.vertices[static_cast<std::size_t>(s.triangles[t][0])];
    const Vector3f b = s.vertices[static_cast<std::size_t>(s.triangles[t][1])];
    const Vector3f c = s.vertices[static_cast<std::size_t>(s.triangles[t][2])];
    EXPECT_GT((b - a).cross(c - a).z(), 0.0f);
  }
  EXPECT_EQ(triangles_of, (std::map<int, int>{{-1, 2}, {7, 2}, {12, 2}}));
  EXPECT_FLOAT_EQ(height_of[7], 0.5f);
  EXPECT_FLOAT_EQ(height_of[12], 1.25f);
  std::set<std::string> names;
  for (const Material& m : s.materials) {
    names.insert(m.name);
    if (m.name == "chair/red") {
      EXPECT_TRUE(m.base_color.isApprox(Eigen::Vector4f(0.8f, 0.1f, 0.1f, 1.0f)));
    }
  }
  EXPECT_TRUE(names.count("structure/floor"));
  EXPECT_TRUE(names.count("chair/red"));
}

TEST_F(MeshExport, TheSameModelGivesTheSameBytes) {
  const std::string a = encodeGlb(model());
  EXPECT_EQ(a.substr(0, 4), "glTF");
  EXPECT_EQ(a, encodeGlb(model()));
  writeGlb(model(), path("m.glb"));
  EXPECT_EQ(readFileText(path("m.glb")), a);
  MeshModel moved = model();
  moved.meshes[1].vertices[0].x() += 0.25f;
  EXPECT_NE(encodeGlb(moved), a);
}

TEST_F(MeshExport, AnUnwritablePathIsAnInputErrorNamingIt) {
  const std::string bad = path("no/such/folder/m.glb");
  try {
    writeGlb(model(), bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), bad);
  }
}

TEST(MeshExportDeathTest, MalformedModelsAreProgrammerErrors) {
  EXPECT_DEATH(encodeGlb(MeshModel{}), "has no meshes");
  MeshModel no_triangles = model();
  no_triangles.meshes[0].triangles.clear();
  EXPECT_DEATH(encodeGlb(no_triangles), "'structure:floor' has no triangles");
  MeshModel bad_index = model();
  bad_index.meshes[1].triangles[0] = Vector3i(0, 1, 4);
  EXPECT_DEATH(encodeGlb(bad_index), "'object:7' has an out-of-range vertex index");
  MeshModel bad_material = model();
  bad_material.meshes[2].material = 2;
  EXPECT_DEATH(encodeGlb(bad_material), "'object:12' has an out-of-range material");
  MeshModel bad_normals = model();
  bad_normals.meshes[0].normals.pop_back();
  EXPECT_DEATH(encodeGlb(bad_normals), "normal count");
}

}  // namespace
}  // namespace navbridge::sim
