#include "bridge/authoring/worldgen/mesher.h"

#include <array>
#include <cmath>
#include <map>
#include <string>

#include "bridge/authoring/worldgen/catalogue.h"

namespace navbridge::bridge::worldgen {
namespace {

// The eight corners of a box, corner k at (bit 0: x, bit 1: y, bit 2: z) of lo/hi.
using Corners = std::array<Eigen::Vector3d, 8>;

// Corner cycles of the six faces; their orientation is fixed up from the outward normal.
constexpr int kFaces[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                              {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};

Corners cornersOf(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Corners c;
  for (int k = 0; k < 8; ++k) {
    c[static_cast<std::size_t>(k)] =
        Eigen::Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  }
  return c;
}

void addBox(sim::NamedMesh& mesh, const Corners& c) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : c) centre += p / 8.0;
  for (const auto& face : kFaces) {
    std::array<Eigen::Vector3d, 4> q;
    Eigen::Vector3d mid = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      q[static_cast<std::size_t>(k)] = c[static_cast<std::size_t>(face[k])];
      mid += q[static_cast<std::size_t>(k)] / 4.0;
    }
    Eigen::Vector3d n = (q[1] - q[0]).cross(q[2] - q[0]);
    if (n.dot(mid - centre) < 0.0) {
      std::swap(q[1], q[3]);
      n = -n;
    }
    if (n.norm() <= 0.0) continue;  // a degenerate face of a flat box
    n.normalize();
    const int base = static_cast<int>(mesh.vertices.size());
    for (const auto& p : q) {
      mesh.vertices.push_back(p.cast<float>());
      mesh.normals.push_back(n.cast<float>());
    }
    mesh.triangles.emplace_back(base, base + 1, base + 2);
    mesh.triangles.emplace_back(base, base + 2, base + 3);
  }
}

Eigen::Vector4f rgba(float r, float g, float b) { return {r, g, b, 1.0f}; }

}  // namespace

sim::MeshModel meshHouse(const House& house) {
  sim::MeshModel model;
  const StructureKind kinds[] = {StructureKind::kFloor, StructureKind::kCeiling,
                                 StructureKind::kWall, StructureKind::kStairs,
                                 StructureKind::kDoorFrame};
  const Eigen::Vector4f colours[] = {rgba(0.55f, 0.40f, 0.26f), rgba(0.95f, 0.95f, 0.93f),
                                     rgba(0.88f, 0.86f, 0.80f), rgba(0.50f, 0.34f, 0.20f),
                                     rgba(0.35f, 0.24f, 0.15f)};
  for (std::size_t k = 0; k < 5; ++k) {
    sim::NamedMesh mesh;
    mesh.name = std::string("structure:") + structureKindName(kinds[k]);
    mesh.material = static_cast<int>(model.materials.size());
    for (const StructureBox& s : house.structure) {
      const StructureKind kind =
          s.kind == StructureKind::kRailing ? StructureKind::kStairs : s.kind;
      if (kind == kinds[k]) addBox(mesh, cornersOf(s.box.min(), s.box.max()));
    }
    if (mesh.triangles.empty()) continue;
    model.materials.push_back({structureKindName(kinds[k]), colours[k]});
    model.meshes.push_back(std::move(mesh));
  }

  std::map<std::string, int> material_of;
  for (const HouseObject& o : house.objects) {
    const SceneObjectInfo& info = o.info;
    const std::string mat_name = info.label + "/" + info.colour;
    auto it = material_of.find(mat_name);
    if (it == material_of.end()) {
      const Eigen::Vector3f c = colourRgb(info.colour);
      it = material_of.emplace(mat_name, static_cast<int>(model.materials.size())).first;
      model.materials.push_back({mat_name, rgba(c.x(), c.y(), c.z())});
    }
    sim::NamedMesh mesh;
    mesh.name = "object:" + std::to_string(info.id);
    mesh.material = it->second;
    const double cy = std::cos(info.yaw), sy = std::sin(info.yaw);
    const double base = info.center.z() - info.size.z() / 2.0;
    for (const Part& p : partsOf(info.label)) {
      const Eigen::Vector3d lo(p.lo.x() * info.size.x(), p.lo.y() * info.size.y(),
                               base + p.lo.z() * info.size.z());
      const Eigen::Vector3d hi(p.hi.x() * info.size.x(), p.hi.y() * info.size.y(),
                               base + p.hi.z() * info.size.z());
      Corners c = cornersOf(lo, hi);
      for (auto& v : c) {
        v = Eigen::Vector3d(info.center.x() + cy * v.x() - sy * v.y(),
                            info.center.y() + sy * v.x() + cy * v.y(), v.z());
      }
      addBox(mesh, c);
    }
    model.meshes.push_back(std::move(mesh));
  }
  return model;
}

}  // namespace navbridge::bridge::worldgen
