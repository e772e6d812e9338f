#include "bridge/world/world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "bridge/graph/nav_graph.h"
#include "sim/core/error.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A y-up OBJ: a 4 x 3 m floor (structure) and two boxes' worth of triangles for objects 1 and 2.
constexpr const char* kMeshObj = R"(v 0 0 0
v 4 0 0
v 4 0 -3
v 0 0 -3
v 1 0 -1
v 1.5 0 -1
v 1.5 0.8 -1
v 3 0 -2
v 3.5 0 -2
v 3.5 2 -2
o structure:floor
f 1 2 3 4
o object:1
f 5 6 7
o object:2
f 8 9 10
)";

std::vector<RoomInfo> sampleRooms() {
  RoomInfo a;
  a.id = "r0";
  a.type = "kitchen";
  a.floor = 0;
  a.floor_z = 0.0;
  a.box = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 3));
  RoomInfo b = a;
  b.id = "r1";
  b.type = "living room";
  b.box = Eigen::AlignedBox2d(Eigen::Vector2d(2, 0), Eigen::Vector2d(4, 3));
  return {a, b};
}

std::vector<SceneObjectInfo> sampleObjects() {
  SceneObjectInfo fridge;
  fridge.id = 1;
  fridge.label = "fridge";
  fridge.colour = "white";
  fridge.room = "r0";
  fridge.center = Eigen::Vector3d(1.25, 1.0, 0.4);
  fridge.size = Eigen::Vector3d(0.5, 0.1, 0.8);
  fridge.yaw = 0.1;
  SceneObjectInfo sofa;
  sofa.id = 2;
  sofa.label = "sofa";
  sofa.colour = "";
  sofa.room = "";
  sofa.center = Eigen::Vector3d(1.0 / 3.0, 2.0, 1.0);
  sofa.size = Eigen::Vector3d(0.5, 0.0, 2.0);
  sofa.yaw = -M_PI / 2;
  return {fridge, sofa};
}

class WorldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::temp_directory_path() /
            ("navbridge_world_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  static void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  WorldSpec sampleSpec(const std::string& name) const {
    WorldSpec spec;
    spec.name = name;
    spec.up_axis = sim::UpAxis::kY;
    spec.scale = 1.0;
    spec.mesh = "house.obj";
    spec.connectivity = "connectivity.json";
    spec.objects = "objects.json";
    spec.episodes = {{"train_r2r", "episodes/train_r2r.json"}};
    spec.provenance = {{"generator", "world_test"}, {"seed", "1"}};
    return spec;
  }

  // A complete world folder `name` under the temp folder; returns its path.
  std::string makeWorld(const std::string& name, const WorldSpec* spec_override = nullptr) const {
    const fs::path dir = root_ / name;
    fs::create_directories(dir);
    const WorldSpec spec = spec_override ? *spec_override : sampleSpec(name);
    write(dir / "house.obj", kMeshObj);
    write(dir / "connectivity.json",
          writeConnectivity(testing::makeRecords(
              {{0.5, 0.5, 1.5}, {2.5, 0.5, 1.5}, {2.5, 2.5, 1.5}}, {{0, 1}, {1, 2}})));
    write(dir / "episodes" / "train_r2r.json", "[]\n");
    writeObjectsJson(sampleRooms(), sampleObjects(), (dir / "objects.json").string());
    writeWorldYaml(spec, (dir / "world.yaml").string());
    return dir.string();
  }

  // loadWorld's error for folder `dir`, or "" when it loads.
  static std::string loadError(const std::string& dir, bool mesh = true) {
    try {
      WorldLoadOptions options;
      options.load_mesh = mesh;
      loadWorld(dir, options);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  fs::path root_;
};

std::string yamlError(const std::string& text) {
  try {
    parseWorldYaml(text, "world.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string objectsError(const std::string& text) {
  try {
    parseObjectsJson(text, "objects.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kMinimalYaml = "name: w\nmesh: m.glb\nconnectivity: c.json\n";

// ------------------------------------------------------------------------------------------
// Loading.

TEST_F(WorldTest, LoadsEverything) {
  const std::string dir = makeWorld("house0001");
  const World w = loadWorld(dir);
  EXPECT_EQ(w.name(), "house0001");
  EXPECT_EQ(w.dir, dir);
  EXPECT_EQ(w.spec.up_axis, sim::UpAxis::kY);
  EXPECT_EQ(w.spec.provenance.at("seed"), "1");
  ASSERT_NE(w.graph, nullptr);
  EXPECT_EQ(w.graph->scanId(), "house0001");
  EXPECT_EQ(w.graph->size(), 3);
  EXPECT_EQ(w.graph->edgeCount(), 2);
  EXPECT_EQ(w.graph->source(), dir + "/connectivity.json");
  EXPECT_EQ(w.connectivityPath(), dir + "/connectivity.json");
  EXPECT_EQ(w.meshPath(), dir + "/house.obj");
  EXPECT_EQ(w.objectsPath(), dir + "/objects.json");
  EXPECT_EQ(w.episodesPath("train_r2r"), dir + "/episodes/train_r2r.json");

  // The y-up mesh is z-up in the world: the floor spans x [0, 4], y [0, 3] at z = 0.
  ASSERT_TRUE(w.scene.has_value());
  EXPECT_EQ(w.scene->triangleCount(), 4u);
  EXPECT_NEAR(w.scene->bounds.min().z(), 0.0, 1e-6);
  EXPECT_NEAR(w.scene->bounds.max().z(), 2.0, 1e-6);
  EXPECT_NEAR(w.scene->bounds.max().y(), 3.0, 1e-6);
  std::multiset<int> ids(w.scene->triangle_object.begin(), w.scene->triangle_object.end());
  EXPECT_EQ(ids, (std::multiset<int>{-1, -1, 1, 2}));

  ASSERT_EQ(w.rooms.size(), 2u);
  EXPECT_EQ(w.rooms[1].type, "living room");
  EXPECT_TRUE(w.rooms[1].box.max().isApprox(Eigen::Vector2d(4, 3)));
  ASSERT_EQ(w.objects.size(), 2u);
  const SceneObjectInfo* sofa = w.findObject(2);
  ASSERT_NE(sofa, nullptr);
  EXPECT_EQ(sofa->label, "sofa");
  EXPECT_EQ(sofa->room, "");
  EXPECT_EQ(sofa->center.x(), 1.0 / 3.0);  // exact: shortest round-trip numbers
  EXPECT_EQ(sofa->yaw, -M_PI / 2);
  EXPECT_EQ(w.findObject(3), nullptr);
  ASSERT_NE(w.findRoom("r0"), nullptr);
  EXPECT_EQ(w.findRoom("r0")->type, "kitchen");
  EXPECT_EQ(w.findRoom("r9"), nullptr);
}

TEST_F(WorldTest, GraphOnlySkipsTheMesh) {
  const std::string dir = makeWorld("w");
  // A broken mesh does not matter when the mesh is skipped, but it must exist.
  write(fs::path(dir) / "house.obj", "this is not a mesh");
  WorldLoadOptions options;
  options.load_mesh = false;
  const World w = loadWorld(dir, options);
  EXPECT_FALSE(w.scene.has_value());
  EXPECT_EQ(w.graph->size(), 3);
  EXPECT_EQ(w.objects.size(), 2u);
  EXPECT_THAT(loadError(dir, true), HasSubstr(dir + "/house.obj: "));
  fs::remove(fs::path(dir) / "house.obj");
  EXPECT_EQ(loadError(dir, false),
            dir + "/world.yaml: mesh: file not found: " + dir + "/house.obj");
}

TEST_F(WorldTest, WorldWithoutObjectsOrEpisodes) {
  WorldSpec spec;
  spec.name = "bare";
  spec.mesh = "house.obj";
  spec.connectivity = "connectivity.json";
  const std::string dir = makeWorld("bare", &spec);
  const World w = loadWorld(dir);
  EXPECT_TRUE(w.objects.empty());
  EXPECT_TRUE(w.rooms.empty());
  EXPECT_TRUE(w.objectsPath().empty());
  // z-up: the OBJ is taken as it is, so the floor lies in the x-z plane.
  EXPECT_NEAR(w.scene->bounds.min().z(), -3.0, 1e-6);
  try {
    w.episodesPath("val");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no episode set \"val\" (the world has: none)"));
  }
}

TEST_F(WorldTest, UnknownEpisodeSet) {
  const std::string dir = makeWorld("w");
  const World w = loadWorld(dir);
  try {
    w.episodesPath("val_unseen");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), (dir + "/world.yaml: episodes: no episode set \"val_unseen\" (the "
                                  "world has: train_r2r)")
                               .c_str());
  }
}

TEST_F(WorldTest, ScaleFromWorldYaml) {
  WorldSpec spec = sampleSpec("scaled");
  spec.scale = 0.5;
  const std::string dir = makeWorld("scaled", &spec);
  const World w = loadWorld(dir);
  EXPECT_NEAR(w.scene->bounds.max().x(), 2.0, 1e-6);
  EXPECT_NEAR(w.scene->bounds.max().z(), 1.0, 1e-6);
}

TEST_F(WorldTest, MissingFilesNameTheKey) {
  const fs::path dir = makeWorld("w");
  fs::remove(dir / "episodes" / "train_r2r.json");
  EXPECT_EQ(loadError(dir.string()), dir.string() +
                                         "/world.yaml: episodes.train_r2r: file not "
                                         "found: " +
                                         dir.string() + "/episodes/train_r2r.json");
  makeWorld("w2");
  fs::remove(root_ / "w2" / "objects.json");
  EXPECT_THAT(loadError((root_ / "w2").string()), HasSubstr("world.yaml: objects: file not found"));
  makeWorld("w3");
  fs::remove(root_ / "w3" / "connectivity.json");
  EXPECT_THAT(loadError((root_ / "w3").string()),
              HasSubstr("world.yaml: connectivity: file not found"));
  EXPECT_EQ(loadError((root_ / "nowhere").string()),
            (root_ / "nowhere").string() + ": not a world folder (no such folder)");
  fs::create_directories(root_ / "empty");
  EXPECT_THAT(loadError((root_ / "empty").string()),
              HasSubstr("empty/world.yaml: cannot open file"));
}

TEST_F(WorldTest, MeshObjectsMustBeListed) {
  const fs::path dir = makeWorld("w");
  std::vector<SceneObjectInfo> objects = sampleObjects();
  objects.pop_back();  // object 2 is in the mesh only
  writeObjectsJson(sampleRooms(), objects, (dir / "objects.json").string());
  EXPECT_EQ(loadError(dir.string()), dir.string() +
                                         "/house.obj: object:2: object id not listed in " +
                                         dir.string() + "/objects.json (1 such ids)");
  EXPECT_EQ(loadError(dir.string(), false), "");
}

TEST_F(WorldTest, BadGraphNamesTheConnectivityFile) {
  const fs::path dir = makeWorld("w");
  write(dir / "connectivity.json", "[{\"image_id\": 3}]");
  EXPECT_THAT(loadError(dir.string(), false), HasSubstr(dir.string() + "/connectivity.json: "));
}

TEST_F(WorldTest, RealSceneThroughWorldYaml) {
  NAVBRIDGE_REQUIRE_SCENES();
  WorldSpec spec = sampleSpec("small_house");
  spec.mesh = testing::scenesDir() + "/aws_small_house/small_house.glb";  // absolute
  spec.objects.clear();
  const std::string dir = makeWorld("small_house", &spec);
  const World w = loadWorld(dir);
  EXPECT_EQ(w.scene->triangleCount(), 145844u);
  EXPECT_NEAR(w.scene->bounds.min().z(), 0.0, 2e-3);
  EXPECT_NEAR(w.scene->bounds.max().z(), 3.0, 1e-3);
  EXPECT_NEAR(w.scene->bounds.max().y(), 5.7, 1e-3);
}

// ------------------------------------------------------------------------------------------
// world.yaml.

TEST(WorldYaml, WritesTheDocumentedFormat) {
  WorldSpec spec;
  spec.name = "house0001";
  spec.up_axis = sim::UpAxis::kZ;
  spec.scale = 1.0;
  spec.mesh = "house.glb";
  spec.connectivity = "connectivity.json";
  spec.objects = "objects.json";
  spec.episodes = {{"train_rxr", "episodes/train_rxr.json"},
                   {"train_r2r", "episodes/train_r2r.json"}};
  spec.provenance = {{"seed", "1"}, {"generator", "navbridge worldgen 0.1.0"}};
  const std::string text = worldYamlText(spec);
  EXPECT_EQ(text,
            "# navbridge world (docs/worlds.md)\n"
            "name: house0001\n"
            "units: metres\n"
            "up_axis: z\n"
            "scale: 1.0\n"
            "mesh: house.glb\n"
            "connectivity: connectivity.json\n"
            "objects: objects.json\n"
            "episodes:\n"
            "  train_r2r: episodes/train_r2r.json\n"
            "  train_rxr: episodes/train_rxr.json\n"
            "provenance:\n"
            "  generator: \"navbridge worldgen 0.1.0\"\n"
            "  seed: \"1\"\n");
  const WorldSpec back = parseWorldYaml(text, "world.yaml");
  EXPECT_EQ(back.name, spec.name);
  EXPECT_EQ(back.episodes, spec.episodes);
  EXPECT_EQ(back.provenance, spec.provenance);
  EXPECT_EQ(worldYamlText(back), text);
}

TEST(WorldYaml, RoundTripsOddValues) {
  WorldSpec spec;
  spec.name = "0042";
  spec.up_axis = sim::UpAxis::kY;
  spec.scale = 0.1 + 0.2;  // not a short decimal
  spec.mesh = "meshes/my house: v2.glb";
  spec.connectivity = "#graph.json";
  spec.provenance = {{"empty", ""}, {"truth", "true"}, {"quote", "say \"hi\"\n"}, {"null", "null"}};
  const WorldSpec back = parseWorldYaml(worldYamlText(spec), "world.yaml");
  EXPECT_EQ(back.name, "0042");
  EXPECT_EQ(back.up_axis, sim::UpAxis::kY);
  EXPECT_EQ(back.scale, spec.scale);
  EXPECT_EQ(back.mesh, spec.mesh);
  EXPECT_EQ(back.connectivity, spec.connectivity);
  EXPECT_TRUE(back.objects.empty());
  EXPECT_EQ(back.provenance, spec.provenance);
}

TEST(WorldYaml, DefaultsOfOptionalKeys) {
  const WorldSpec spec = parseWorldYaml(kMinimalYaml, "world.yaml");
  EXPECT_EQ(spec.up_axis, sim::UpAxis::kZ);
  EXPECT_EQ(spec.scale, 1.0);
  EXPECT_TRUE(spec.objects.empty());
  EXPECT_TRUE(spec.episodes.empty());
  EXPECT_TRUE(spec.provenance.empty());
  EXPECT_EQ(parseWorldYaml(std::string(kMinimalYaml) + "scale: 2\n", "world.yaml").scale, 2.0);
  EXPECT_EQ(parseWorldYaml(std::string(kMinimalYaml) + "scale: +2.5e-1\n", "world.yaml").scale,
            0.25);
}

TEST(WorldYaml, StrictErrors) {
  const std::string m = kMinimalYaml;
  EXPECT_EQ(yamlError(m + "up_axis: x\n"), "world.yaml: up_axis: expected z or y, got x");
  EXPECT_EQ(yamlError(m + "units: centimetres\n"),
            "world.yaml: units: expected metres, got centimetres");
  EXPECT_EQ(yamlError(m + "colour: red\n"),
            "world.yaml: colour: unknown key (expected name, units, up_axis, scale, mesh, "
            "connectivity, objects, episodes, provenance)");
  EXPECT_EQ(yamlError(m + "mesh: other.glb\n"), "world.yaml: mesh: key given more than once");
  EXPECT_EQ(yamlError("name: w\nconnectivity: c.json\n"), "world.yaml: mesh: missing key");
  EXPECT_EQ(yamlError("mesh: m\nconnectivity: c.json\n"), "world.yaml: name: missing key");
  EXPECT_EQ(yamlError(m + "scale: abc\n"), "world.yaml: scale: expected a number, got 'abc'");
  EXPECT_EQ(yamlError(m + "scale: \"2\"\n"), "world.yaml: scale: expected a number, got '2'");
  EXPECT_EQ(yamlError(m + "scale: .inf\n"),
            "world.yaml: scale: expected a finite number, got .inf");
  EXPECT_EQ(yamlError(m + "scale: 0\n"), "world.yaml: scale: expected a number > 0, got 0");
  EXPECT_EQ(yamlError(m + "scale: [1, 2]\n"), "world.yaml: scale: expected a number, got a list");
  EXPECT_EQ(yamlError("name: [a, b]\nmesh: m\nconnectivity: c\n"),
            "world.yaml: name: expected a string, got a list");
  EXPECT_EQ(yamlError("name: my house\nmesh: m\nconnectivity: c\n"),
            "world.yaml: name: expected a name without spaces or slashes (it is the scan id), got "
            "\"my house\"");
  EXPECT_EQ(yamlError("name: h\xc3\nmesh: m\nconnectivity: c\n"),
            "world.yaml: name: invalid UTF-8 in \"h\\xC3\" (names, ids and paths must be UTF-8)");
  EXPECT_EQ(yamlError("name: w\nmesh:\nconnectivity: c\n"),
            "world.yaml: mesh: expected a string, got nothing");
  EXPECT_EQ(yamlError("name: w\nmesh: \"\"\nconnectivity: c\n"),
            "world.yaml: mesh: expected a non-empty string");
  EXPECT_EQ(yamlError(m + "episodes: [a.json]\n"),
            "world.yaml: episodes: expected a mapping, got a list");
  EXPECT_EQ(yamlError(m + "episodes:\n  train: {file: a.json}\n"),
            "world.yaml: episodes.train: expected a string, got a mapping");
  EXPECT_EQ(yamlError(m + "provenance:\n  seed: 1\n  seed: 2\n"),
            "world.yaml: provenance.seed: key given more than once");
  EXPECT_EQ(yamlError(m + "provenance: seed\n"),
            "world.yaml: provenance: expected a mapping, got 'seed'");
  EXPECT_EQ(yamlError("- name: w\n"),
            "world.yaml: expected a mapping of world keys (name, units, up_axis, scale, mesh, "
            "connectivity, objects, episodes, provenance), got a list");
  EXPECT_THAT(yamlError(""), HasSubstr("world.yaml: expected a mapping of world keys"));
  EXPECT_EQ(yamlError("name: w\nmesh: [a\n"),
            "world.yaml: line 3, column 1: malformed YAML: end of sequence flow not found");
}

TEST_F(WorldTest, WriterRejectsSpecsThatWouldNotLoad) {
  WorldSpec spec = sampleSpec("w");
  spec.name = "";
  const std::string out = (root_ / "world.yaml").string();
  try {
    writeWorldYaml(spec, out);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), out + ": name: expected a non-empty string");
  }
  EXPECT_FALSE(fs::exists(out));
  spec = sampleSpec("w");
  spec.scale = -1.0;
  EXPECT_THROW(writeWorldYaml(spec, out), InputError);
  spec = sampleSpec("w");
  EXPECT_THROW(writeWorldYaml(spec, (root_ / "no" / "such" / "dir" / "world.yaml").string()),
               InputError);
}

// ------------------------------------------------------------------------------------------
// objects.json.

TEST_F(WorldTest, ObjectsJsonFormatAndRoundTrip) {
  const std::string text = objectsJsonText(sampleRooms(), sampleObjects());
  EXPECT_EQ(text,
            "{\n"
            "  \"rooms\": [\n"
            "    {\"id\":\"r0\",\"type\":\"kitchen\",\"floor\":0,\"floor_z\":0.0,"
            "\"box\":[0.0,0.0,2.0,3.0]},\n"
            "    {\"id\":\"r1\",\"type\":\"living room\",\"floor\":0,\"floor_z\":0.0,"
            "\"box\":[2.0,0.0,4.0,3.0]}\n"
            "  ],\n"
            "  \"objects\": [\n"
            "    {\"id\":1,\"label\":\"fridge\",\"colour\":\"white\",\"room\":\"r0\","
            "\"center\":[1.25,1.0,0.4],\"size\":[0.5,0.1,0.8],\"yaw\":0.1},\n"
            "    {\"id\":2,\"label\":\"sofa\",\"colour\":\"\",\"room\":\"\","
            "\"center\":[0.3333333333333333,2.0,1.0],\"size\":[0.5,0.0,2.0],"
            "\"yaw\":-1.5707963267948966}\n"
            "  ]\n"
            "}\n");
  const WorldObjects back = parseObjectsJson(text, "objects.json");
  EXPECT_EQ(objectsJsonText(back.rooms, back.objects), text);
  EXPECT_EQ(objectsJsonText({}, {}), "{\n  \"rooms\": [],\n  \"objects\": []\n}\n");
  EXPECT_TRUE(parseObjectsJson("{\"rooms\": [], \"objects\": []}", "o").objects.empty());
}

TEST(ObjectsJson, StrictErrors) {
  const std::string room =
      R"({"id": "r0", "type": "kitchen", "floor": 0, "floor_z": 0.0, "box": [0, 0, 1, 1]})";
  const auto obj = [](const std::string& fields) {
    return R"({"rooms": [{"id": "r0", "type": "kitchen", "floor": 0, "floor_z": 0.0, "box": [0, 0, 1, 1]}], "objects": [)" +
           fields + "]}";
  };
  const std::string good =
      R"({"id": 1, "label": "bed", "colour": "red", "room": "r0", "center": [0, 0, 0], "size": [1, 1, 1], "yaw": 0})";
  EXPECT_EQ(objectsError(obj(good)), "");
  EXPECT_EQ(objectsError(R"({"rooms": []})"), "objects.json: objects: missing field");
  EXPECT_EQ(objectsError(R"({"rooms": [], "objects": [], "doors": []})"),
            "objects.json: doors: unknown field (expected rooms, objects)");
  EXPECT_EQ(objectsError(R"({"rooms": {}, "objects": []})"),
            "objects.json: rooms: expected an array, got an object");
  EXPECT_EQ(objectsError("[]"), "objects.json: (top level): expected an object, got an array");
  EXPECT_EQ(
      objectsError(
          R"({"rooms": [{"id": "r0", "type": "kitchen", "floor": 0, "floor_z": 0, "box": [0, 0, 1]}], "objects": []})"),
      "objects.json: rooms[0].box: expected 4 numbers [xmin, ymin, xmax, ymax], got 3 "
      "elements");
  EXPECT_EQ(
      objectsError(
          R"({"rooms": [{"id": "r0", "type": "kitchen", "floor": 0, "floor_z": 0, "box": [2, 0, 1, 1]}], "objects": []})"),
      "objects.json: rooms[0].box: expected xmin <= xmax and ymin <= ymax, got [2, 0, 1, 1]");
  EXPECT_EQ(
      objectsError(
          R"({"rooms": [{"id": "r0", "type": "kitchen", "floor": 0.5, "floor_z": 0, "box": [0, 0, 1, 1]}], "objects": []})"),
      "objects.json: rooms[0].floor: expected an integer, got 0.5");
  EXPECT_EQ(objectsError("{\"rooms\": [" + room + ", " + room + "], \"objects\": []}"),
            "objects.json: rooms[1].id: duplicate room id r0");
  EXPECT_EQ(
      objectsError(
          R"({"rooms": [{"id": "r0", "type": "kitchen", "floor": 0, "floor_z": 0, "box": [0, 0, 1, 1], "colour": "red"}], "objects": []})"),
      "objects.json: rooms[0].colour: unknown field (expected id, type, floor, floor_z, box)");
  EXPECT_EQ(
      objectsError(obj(
          R"({"id": 1, "label": "bed", "colour": "red", "room": "r0", "center": [0, 0, 0], "size": [1, 1, 1]})")),
      "objects.json: objects[0].yaw: missing field");
  EXPECT_EQ(
      objectsError(obj(
          R"({"id": -1, "label": "bed", "colour": "red", "room": "r0", "center": [0, 0, 0], "size": [1, 1, 1], "yaw": 0})")),
      "objects.json: objects[0].id: expected an integer in [0, 2147483647], got -1");
  EXPECT_EQ(
      objectsError(obj(
          R"({"id": 1, "label": "", "colour": "red", "room": "r0", "center": [0, 0, 0], "size": [1, 1, 1], "yaw": 0})")),
      "objects.json: objects[0].label: expected a non-empty string");
  EXPECT_EQ(
      objectsError(obj(
          R"({"id": 1, "label": "bed", "colour": "red", "room": "r7", "center": [0, 0, 0], "size": [1, 1, 1], "yaw": 0})")),
      "objects.json: objects[0].room: unknown room r7 (not in rooms)");
  EXPECT_EQ(
      objectsError(obj(
          R"({"id": 1, "label": "bed", "colour": "red", "room": "r0", "center": [0, "0", 0], "size": [1, 1, 1], "yaw": 0})")),
      "objects.json: objects[0].center[1]: expected a number, got a string");
  EXPECT_EQ(
      objectsError(obj(
          R"({"id": 1, "label": "bed", "colour": "red", "room": "r0", "center": [0, 0, 0], "size": [1, -1, 1], "yaw": 0})")),
      "objects.json: objects[0].size: expected sizes >= 0, got [1, -1, 1]");
  EXPECT_EQ(
      objectsError(obj(
          R"({"id": 1, "label": "bed", "colour": 3, "room": "r0", "center": [0, 0, 0], "size": [1, 1, 1], "yaw": 0})")),
      "objects.json: objects[0].colour: expected a string, got a number");
  EXPECT_EQ(objectsError(obj(good + ", " + good)),
            "objects.json: objects[1].id: duplicate object id 1");
  EXPECT_THAT(objectsError("{"), HasSubstr("objects.json: line 1, column 2: malformed JSON"));
}

TEST_F(WorldTest, ObjectsWriterRejectsWhatWouldNotLoad) {
  std::vector<SceneObjectInfo> objects = sampleObjects();
  objects[1].id = objects[0].id;
  const std::string out = (root_ / "objects.json").string();
  EXPECT_THROW(writeObjectsJson(sampleRooms(), objects, out), InputError);
  objects = sampleObjects();
  objects[0].yaw = std::nan("");
  EXPECT_THROW(writeObjectsJson(sampleRooms(), objects, out), InputError);
  objects = sampleObjects();
  objects[0].room = "r9";
  try {
    writeObjectsJson(sampleRooms(), objects, out);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), out + ": objects[0].room: unknown room r9 (not in rooms)");
  }
  EXPECT_FALSE(fs::exists(out));
}

// ------------------------------------------------------------------------------------------
// Navigation graph sets.

TEST_F(WorldTest, GraphSetIntegration) {
  const World a = loadWorld(makeWorld("a"));
  const World b = loadWorld(makeWorld("b"));
  NavGraphSet set;
  addWorldGraph(set, a);
  addWorldGraph(set, b);
  EXPECT_EQ(set.scanIds(), (std::vector<std::string>{"a", "b"}));
  const NavGraph& g = set.scan("a");
  EXPECT_NE(&g, a.graph.get());  // the set holds its own copy
  EXPECT_EQ(g.size(), a.graph->size());
  EXPECT_EQ(g.source(), a.graph->source());
  EXPECT_EQ(writeConnectivity(g.records()), writeConnectivity(a.graph->records()));
  EXPECT_DOUBLE_EQ(g.distance(0, 2), a.graph->distance(0, 2));
  try {
    addWorldGraph(set, a);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              a.dir + "/world.yaml: name: a graph named a is already loaded");
  }
  // The world's graph outlives the world.
  std::shared_ptr<const NavGraph> kept;
  {
    const World c = loadWorld(makeWorld("c"));
    kept = c.graph;
  }
  EXPECT_EQ(kept->scanId(), "c");
}

TEST_F(WorldTest, LoadWorldGraphs) {
  const std::string a = makeWorld("a");
  const std::string b = makeWorld("b");
  const NavGraphSet set = loadWorldGraphs({b, a});
  EXPECT_EQ(set.scanIds(), (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(set.scan("a").edgeCount(), 2);
  // Two folders of one name.
  WorldSpec spec = sampleSpec("a");
  const std::string a2 = makeWorld("a2", &spec);
  try {
    loadWorldGraphs({a, a2});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), a2 + "/world.yaml: name: a graph named a is already loaded");
  }
}

}  // namespace
}  // namespace navbridge::bridge
