// Scene and world loading (issue 3 budgets: the 146 k-triangle aws_small_house ≤ 1 s, a bundled
// world ≤ 0.2 s).
//
//   BM_LoadScene/small_house      sim::loadScene of ../shared small_house.glb (y-up), as used
//   BM_AssimpReadFile/<flags>     assimp alone on the same file: aiProcess_Triangulate (what
//                                 loadScene uses) against Triangulate | JoinIdenticalVertices
//   BM_LoadWorld/full|graph_only  loadWorld of a generated world folder (12 rooms, 96 objects
//                                 as separate GLB nodes, 54 k triangles, 48-node graph)
//   BM_LoadBundledWorlds          every worlds/*/world.yaml of the source tree, when there are any
//
// The small-house benchmarks report an error (and run nothing) when ../shared/data/scenes is
// absent.
//
//   bench_scene --benchmark_filter=BM_Load

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <benchmark/benchmark.h>
#include <unistd.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "bridge/graph/nav_graph.h"
#include "bridge/world/world.h"
#include "sim/scene.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

std::string smallHouse() {
  return std::string(NAVBRIDGE_SHARED_DIR) + "/data/scenes/aws_small_house/small_house.glb";
}

void BM_LoadScene(benchmark::State& state) {
  const std::string file = smallHouse();
  if (!fs::exists(file)) {
    state.SkipWithError("../shared/data/scenes/aws_small_house is absent");
    return;
  }
  std::size_t triangles = 0;
  for (auto _ : state) {
    const sim::Scene s = sim::loadScene(file, {sim::UpAxis::kY, 1.0});
    triangles = s.triangleCount();
    benchmark::DoNotOptimize(s.vertices.data());
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK(BM_LoadScene)->Name("BM_LoadScene/small_house")->Unit(benchmark::kMillisecond);

void BM_AssimpReadFile(benchmark::State& state) {
  const std::string file = smallHouse();
  if (!fs::exists(file)) {
    state.SkipWithError("../shared/data/scenes/aws_small_house is absent");
    return;
  }
  const unsigned flags = static_cast<unsigned>(state.range(0));
  for (auto _ : state) {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(file, flags);
    if (scene == nullptr) {
      state.SkipWithError(importer.GetErrorString());
      return;
    }
    benchmark::DoNotOptimize(scene->mNumMeshes);
  }
  state.SetLabel(flags & aiProcess_JoinIdenticalVertices ? "Triangulate|JoinIdenticalVertices"
                                                         : "Triangulate");
}
BENCHMARK(BM_AssimpReadFile)
    ->Arg(aiProcess_Triangulate)
    ->Arg(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices)
    ->Unit(benchmark::kMillisecond);

// ------------------------------------------------------------------------------------------
// A generated world folder, written once per process.

// A box of n x n quads per face (12 n^2 triangles), centred at the origin with half sizes h.
aiMesh* boxMesh(const std::string& name, const aiVector3D& h, unsigned n, unsigned material) {
  std::vector<aiVector3D> v;
  std::vector<unsigned> idx;
  for (int axis = 0; axis < 3; ++axis) {
    for (float sign : {-1.0f, 1.0f}) {
      const unsigned base = static_cast<unsigned>(v.size());
      for (unsigned i = 0; i <= n; ++i) {
        for (unsigned j = 0; j <= n; ++j) {
          const float a = -1.0f + 2.0f * static_cast<float>(i) / static_cast<float>(n);
          const float b = -1.0f + 2.0f * static_cast<float>(j) / static_cast<float>(n);
          float p[3];
          p[axis] = sign;
          p[(axis + 1) % 3] = a;
          p[(axis + 2) % 3] = b;
          v.emplace_back(p[0] * h.x, p[1] * h.y, p[2] * h.z);
        }
      }
      for (unsigned i = 0; i < n; ++i) {
        for (unsigned j = 0; j < n; ++j) {
          const unsigned q = base + i * (n + 1) + j;
          for (unsigned k : {q, q + n + 1, q + n + 2, q, q + n + 2, q + 1}) idx.push_back(k);
        }
      }
    }
  }
  auto* m = new aiMesh();
  m->mName = aiString(name);
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mMaterialIndex = material;
  m->mNumVertices = static_cast<unsigned>(v.size());
  m->mVertices = new aiVector3D[v.size()];
  for (std::size_t i = 0; i < v.size(); ++i) m->mVertices[i] = v[i];
  m->mNumFaces = static_cast<unsigned>(idx.size() / 3);
  m->mFaces = new aiFace[m->mNumFaces];
  for (unsigned f = 0; f < m->mNumFaces; ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices = new unsigned[3]{idx[3 * f], idx[3 * f + 1], idx[3 * f + 2]};
  }
  return m;
}

std::string benchId(int i) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%032x", static_cast<unsigned>(i));
  return buf;
}

// 4 x 3 rooms of 4 m, each with a floor slab, 8 objects and 4 graph nodes; y-up GLB like glTF.
std::string writeGeneratedWorld() {
  const fs::path dir =
      fs::temp_directory_path() / ("navbridge_scene_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  constexpr int kRoomsX = 4;
  constexpr int kRoomsY = 3;
  constexpr float kRoom = 4.0f;
  constexpr int kObjectsPerRoom = 8;

  std::vector<aiMesh*> meshes;
  std::vector<std::pair<std::string, aiVector3D>> placements;  // node name, translation (file)
  std::vector<RoomInfo> rooms;
  std::vector<SceneObjectInfo> objects;
  for (int ry = 0; ry < kRoomsY; ++ry) {
    for (int rx = 0; rx < kRoomsX; ++rx) {
      const float x0 = kRoom * static_cast<float>(rx);
      const float y0 = kRoom * static_cast<float>(ry);
      RoomInfo room;
      room.id = "r" + std::to_string(rooms.size());
      room.type = "bedroom";
      room.box =
          Eigen::AlignedBox2d(Eigen::Vector2d(x0, y0), Eigen::Vector2d(x0 + kRoom, y0 + kRoom));
      // Floor slab, then walls as thin boxes; file frame is y-up: W (x, y, z) = file (x, -z, y).
      meshes.push_back(boxMesh("structure:floor", {2.0f, 0.05f, 2.0f}, 4, 0));
      placements.emplace_back("floor", aiVector3D(x0 + 2.0f, -0.05f, -(y0 + 2.0f)));
      meshes.push_back(boxMesh("structure:wall", {2.0f, 1.4f, 0.05f}, 6, 0));
      placements.emplace_back("wall", aiVector3D(x0 + 2.0f, 1.4f, -y0));
      meshes.push_back(boxMesh("structure:wall", {0.05f, 1.4f, 2.0f}, 6, 0));
      placements.emplace_back("wall", aiVector3D(x0, 1.4f, -(y0 + 2.0f)));
      for (int k = 0; k < kObjectsPerRoom; ++k) {
        SceneObjectInfo o;
        o.id = static_cast<int>(objects.size());
        o.label = "chair";
        o.colour = "red";
        o.room = room.id;
        const float ox = x0 + 0.5f + 0.4f * static_cast<float>(k);
        const float oy = y0 + 0.5f + 0.3f * static_cast<float>(k % 4);
        o.center = Eigen::Vector3d(ox, oy, 0.4);
        o.size = Eigen::Vector3d(0.3, 0.3, 0.8);
        meshes.push_back(boxMesh("object:" + std::to_string(o.id), {0.15f, 0.4f, 0.15f}, 6, 1));
        placements.emplace_back("object:" + std::to_string(o.id), aiVector3D(ox, 0.4f, -oy));
        objects.push_back(o);
      }
      rooms.push_back(room);
    }
  }

  aiScene scene;
  scene.mNumMaterials = 2;
  scene.mMaterials = new aiMaterial* [2] { new aiMaterial(), new aiMaterial() };
  for (unsigned i = 0; i < 2; ++i) {
    const aiColor4D c(0.5f * static_cast<float>(i + 1), 0.5f, 0.5f, 1.0f);
    scene.mMaterials[i]->AddProperty(&c, 1, AI_MATKEY_BASE_COLOR);
  }
  scene.mNumMeshes = static_cast<unsigned>(meshes.size());
  scene.mMeshes = new aiMesh*[meshes.size()];
  scene.mRootNode = new aiNode("root");
  scene.mRootNode->mNumChildren = static_cast<unsigned>(meshes.size());
  scene.mRootNode->mChildren = new aiNode*[meshes.size()];
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    scene.mMeshes[i] = meshes[i];
    auto* node = new aiNode(placements[i].first);
    node->mParent = scene.mRootNode;
    aiMatrix4x4::Translation(placements[i].second, node->mTransformation);
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{static_cast<unsigned>(i)};
    scene.mRootNode->mChildren[i] = node;
  }
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, "glb2", (dir / "house.glb").string()) != aiReturn_SUCCESS) {
    std::fprintf(stderr, "cannot write the benchmark world: %s\n", exporter.GetErrorString());
    std::abort();
  }

  // Graph: 4 nodes per room on a 2 m grid, edges between grid neighbours.
  const int gx = 2 * kRoomsX;
  const int gy = 2 * kRoomsY;
  const int n = gx * gy;
  std::vector<ViewpointRecord> records(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    ViewpointRecord& r = records[static_cast<std::size_t>(i)];
    r.image_id = benchId(i);
    const double x = 1.0 + 2.0 * (i % gx);
    const double y = 1.0 + 2.0 * (i / gx);
    r.pose = {1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, 1.5, 0, 0, 0, 1};
    r.visible.assign(static_cast<std::size_t>(n), false);
    r.unobstructed.assign(static_cast<std::size_t>(n), false);
    r.height = 1.5;
  }
  for (int i = 0; i < n; ++i) {
    for (int j : {i + 1, i + gx}) {
      if (j >= n || (j == i + 1 && (i + 1) % gx == 0)) continue;
      for (auto [a, b] : {std::pair{i, j}, std::pair{j, i}}) {
        records[static_cast<std::size_t>(a)].unobstructed[static_cast<std::size_t>(b)] = true;
        records[static_cast<std::size_t>(a)].visible[static_cast<std::size_t>(b)] = true;
      }
    }
  }
  std::ofstream(dir / "connectivity.json") << writeConnectivity(records);
  writeObjectsJson(rooms, objects, (dir / "objects.json").string());
  WorldSpec spec;
  spec.name = "bench_house";
  spec.up_axis = sim::UpAxis::kY;
  spec.mesh = "house.glb";
  spec.connectivity = "connectivity.json";
  spec.objects = "objects.json";
  spec.provenance = {{"generator", "bench/scene_bench.cpp"}};
  writeWorldYaml(spec, (dir / "world.yaml").string());
  return dir.string();
}

struct GeneratedWorld {
  GeneratedWorld() : dir(writeGeneratedWorld()) {}
  ~GeneratedWorld() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string dir;
};

const std::string& generatedWorld() {
  static const GeneratedWorld world;
  return world.dir;
}

void BM_LoadWorld(benchmark::State& state) {
  const std::string& dir = generatedWorld();
  WorldLoadOptions options;
  options.load_mesh = state.range(0) != 0;
  std::size_t triangles = 0;
  for (auto _ : state) {
    const World w = loadWorld(dir, options);
    triangles = w.scene ? w.scene->triangleCount() : 0;
    benchmark::DoNotOptimize(w.graph.get());
  }
  state.counters["triangles"] = static_cast<double>(triangles);
  state.SetLabel(options.load_mesh ? "full" : "graph_only");
}
BENCHMARK(BM_LoadWorld)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_LoadBundledWorlds(benchmark::State& state) {
  const fs::path worlds = fs::path(__FILE__).parent_path().parent_path() / "worlds";
  std::vector<std::string> dirs;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(worlds, ec)) {
    if (fs::exists(entry.path() / "world.yaml")) dirs.push_back(entry.path().string());
  }
  if (dirs.empty()) {
    state.SkipWithError("no worlds/*/world.yaml in the source tree yet");
    return;
  }
  for (auto _ : state) {
    for (const std::string& d : dirs) benchmark::DoNotOptimize(loadWorld(d).graph.get());
  }
  state.counters["worlds"] = static_cast<double>(dirs.size());
  state.counters["per_world_ms"] = benchmark::Counter(
      static_cast<double>(dirs.size()) * 1e-3,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_LoadBundledWorlds)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace navbridge::bridge

BENCHMARK_MAIN();
