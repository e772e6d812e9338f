// Meshing a procedural house (bridge/authoring/worldgen/mesher.h): one mesh a structure kind
// and one an object, materials by kind and by class and colour, boxes with outward
// counter-clockwise faces and flat normals, objects placed by their pose.

#include "bridge/authoring/worldgen/mesher.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "bridge/authoring/worldgen/catalogue.h"

namespace navbridge::bridge::worldgen {
namespace {

using Eigen::AlignedBox3d;
using Eigen::Vector3d;
using Eigen::Vector3f;

HouseObject object(int id, const std::string& label, const std::string& colour,
                   const Vector3d& center, const Vector3d& size, double yaw = 0.0) {
  HouseObject o;
  o.info.id = id;
  o.info.label = label;
  o.info.colour = colour;
  o.info.center = center;
  o.info.size = size;
  o.info.yaw = yaw;
  return o;
}

House house() {
  House h;
  h.levels = {{0.0, 2.8}};
  h.structure = {
      {StructureKind::kWall, 0, AlignedBox3d(Vector3d(0, 0, 0), Vector3d(0.12, 4, 2.8))},
      {StructureKind::kFloor, 0, AlignedBox3d(Vector3d(0, 0, 0), Vector3d(6, 4, 0))},  // flat
      {StructureKind::kStairs, 0, AlignedBox3d(Vector3d(4, 0, 0), Vector3d(4.27, 1, 0.18))},
      {StructureKind::kRailing, 0, AlignedBox3d(Vector3d(4, 1, 0), Vector3d(5, 1.05, 1))},
      {StructureKind::kWall, 0, AlignedBox3d(Vector3d(5.88, 0, 0), Vector3d(6, 4, 2.8))},
  };
  h.objects = {object(3, "table", "red", {2, 2, 0.5}, {1, 0.6, 1.0}),
               object(4, "wardrobe", "white", {1, 3, 1.0}, {1.2, 0.6, 2.0}, 3.14159265358979 / 2),
               object(5, "table", "red", {3, 1, 0.4}, {0.8, 0.8, 0.8}),
               object(6, "lamp", "", {5, 3, 0.75}, {0.3, 0.3, 1.5})};
  return h;
}

AlignedBox3d boundsOf(const sim::NamedMesh& m) {
  AlignedBox3d b;
  for (const Vector3f& v : m.vertices) b.extend(v.cast<double>());
  return b;
}

TEST(Mesher, OneMeshAStructureKindAndOneAnObject) {
  const sim::MeshModel model = meshHouse(house());
  std::vector<std::string> names;
  for (const auto& m : model.meshes) names.push_back(m.name);
  // No ceiling or door frame in this house: no mesh for them. Railings are stairs.
  EXPECT_EQ(names,
            (std::vector<std::string>{"structure:floor", "structure:wall", "structure:stairs",
                                      "object:3", "object:4", "object:5", "object:6"}));
  std::vector<std::string> materials;
  for (const auto& m : model.materials) materials.push_back(m.name);
  EXPECT_EQ(materials, (std::vector<std::string>{"floor", "wall", "stairs", "table/red",
                                                 "wardrobe/white", "lamp/"}));
  EXPECT_EQ(model.meshes[3].material, model.meshes[5].material);  // both red tables
  EXPECT_EQ(model.materials[3].base_color.head<3>(), colourRgb("red"));
  EXPECT_EQ(model.materials[5].base_color.head<3>(), colourRgb(""));  // unknown: grey
  EXPECT_EQ(model.materials[3].base_color.w(), 1.0f);
}

TEST(Mesher, BoxesHaveOutwardFacesAndFlatNormals) {
  const sim::MeshModel model = meshHouse(house());
  std::map<std::string, std::size_t> triangles;
  int up = 0;  // upward triangles of the flat floor
  for (const auto& m : model.meshes) {
    triangles[m.name] = m.triangles.size();
    ASSERT_EQ(m.normals.size(), m.vertices.size());
    const Vector3d centre = boundsOf(m).center();
    for (const Eigen::Vector3i& t : m.triangles) {
      const Vector3f a = m.vertices[static_cast<std::size_t>(t[0])];
      const Vector3f b = m.vertices[static_cast<std::size_t>(t[1])];
      const Vector3f c = m.vertices[static_cast<std::size_t>(t[2])];
      const Vector3f n = (b - a).cross(c - a).normalized();
      for (int k = 0; k < 3; ++k) {
        // The normal of every corner is the face's, which the winding gives.
        EXPECT_TRUE(m.normals[static_cast<std::size_t>(t[k])].isApprox(n, 1e-5f)) << m.name;
      }
      if (m.name == "object:4") {
        // One box: every face looks away from its centre.
        const Vector3d mid = ((a + b + c) / 3.0f).cast<double>();
        EXPECT_GT(n.cast<double>().dot(mid - centre), 0.0) << m.name;
      }
      if (m.name == "structure:floor") {
        // A flat box is two-sided: its top faces up, its bottom down.
        EXPECT_NEAR(std::abs(n.z()), 1.0f, 1e-6f);
        up += n.z() > 0.0f ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(triangles["structure:wall"], 2u * 12u);
  EXPECT_EQ(triangles["structure:stairs"], 2u * 12u);
  EXPECT_EQ(triangles["structure:floor"], 4u);  // a flat box keeps its top and bottom only
  EXPECT_EQ(up, 2);
  EXPECT_EQ(triangles["object:3"], partsOf("table").size() * 12u);
  EXPECT_EQ(triangles["object:4"], 12u);  // a class without a shape is one box
}

TEST(Mesher, ObjectsFillTheirPosedBoxes) {
  const sim::MeshModel model = meshHouse(house());
  const AlignedBox3d table = boundsOf(model.meshes[3]);
  EXPECT_TRUE(table.min().isApprox(Vector3d(1.5, 1.7, 0.0), 1e-6));
  EXPECT_TRUE(table.max().isApprox(Vector3d(2.5, 2.3, 1.0), 1e-6));
  // Turned a quarter: 1.2 m wide along y, 0.6 m deep along x.
  const AlignedBox3d wardrobe = boundsOf(model.meshes[4]);
  EXPECT_NEAR(wardrobe.min().x(), 0.7, 1e-5);
  EXPECT_NEAR(wardrobe.max().x(), 1.3, 1e-5);
  EXPECT_NEAR(wardrobe.min().y(), 2.4, 1e-5);
  EXPECT_NEAR(wardrobe.max().y(), 3.6, 1e-5);
  EXPECT_NEAR(wardrobe.max().z(), 2.0, 1e-6);
  // Structure boxes are meshed where they are.
  const AlignedBox3d walls = boundsOf(model.meshes[1]);
  EXPECT_TRUE(walls.min().isApprox(Vector3d(0, 0, 0)));
  EXPECT_TRUE(walls.max().isApprox(Vector3d(6, 4, 2.8), 1e-6));
}

TEST(Mesher, AnEmptyHouseHasNoMeshes) {
  const sim::MeshModel model = meshHouse(House{});
  EXPECT_TRUE(model.meshes.empty());
  EXPECT_TRUE(model.materials.empty());
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
