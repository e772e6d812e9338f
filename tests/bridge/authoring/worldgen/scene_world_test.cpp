// A world folder around a real scene mesh and a built graph
// (bridge/authoring/worldgen/scene_world.h): generic instructions from the path's geometry, the
// files written (the mesh and what it names byte for byte, the graph, world.yaml, episodes),
// determinism, and input errors naming the file.

#include "bridge/authoring/worldgen/scene_world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bridge/graph/episodes.h"
#include "bridge/world/world.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge::worldgen {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
using ::testing::HasSubstr;

const std::string kHouse = fx::sourceDir() + "/worlds/house0001";

// Camera centres: 0 (0, 0), 1 (0, 2), 2 (0, 4), 3 (2, 4), and 4 (2, 7) two metres up (stairs).
std::unique_ptr<NavGraph> graph() {
  return fx::makeGraph("g", {{0, 0, 1.5}, {0, 2, 1.5}, {0, 4, 1.5}, {2, 4, 1.5}, {2, 7, 3.5}},
                       {{0, 1}, {1, 2}, {2, 3}, {3, 4}});
}

std::string text(const std::vector<Instruction>& v, std::size_t k) { return v.at(k).text; }

TEST(GenericInstructions, StraightOnInThreeWordings) {
  const auto g = graph();
  const auto v = genericInstructions(*g, {0, 1, 2}, 0.0, 3, 0);  // facing +y, the way to go
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(text(v, 0), "Walk about 4 metres. Stop there.");
  EXPECT_EQ(text(v, 1), "Go forward about 4 metres and wait there.");
  EXPECT_EQ(text(v, 2), "Walk about 4 metres and stop.");
  // The seed picks the first wording.
  EXPECT_EQ(text(genericInstructions(*g, {0, 1, 2}, 0.0, 1, 1), 0), text(v, 1));
}

TEST(GenericInstructions, TurnsAreRelativeToTheHeadingAndLegsMerge) {
  const auto g = graph();
  // Up +y, then right (+x is clockwise of +y).
  EXPECT_EQ(text(genericInstructions(*g, {0, 1, 2, 3}, 0.0, 1, 0), 0),
            "Walk about 4 metres, then turn right and walk about 2 metres. Stop there.");
  // Facing -y at the start: turn around first.
  EXPECT_EQ(text(genericInstructions(*g, {0, 1, 2}, kPi, 1, 0), 0),
            "Turn around and walk about 4 metres. Stop there.");
  // Facing +x: a left turn; back the other way the turn is to the left again.
  EXPECT_EQ(text(genericInstructions(*g, {0, 1}, kPi / 2, 1, 0), 0),
            "Turn left and walk about 2 metres. Stop there.");
  EXPECT_EQ(text(genericInstructions(*g, {3, 2, 1}, degToRad(270.0), 1, 0), 0),
            "Walk about 2 metres, then turn left and walk about 2 metres. Stop there.");
  // A short path is still "about 1 metre"; a climb of more than a metre is the stairs.
  EXPECT_EQ(text(genericInstructions(*g, {3, 4}, 0.0, 1, 0), 0), "Go up the stairs. Stop there.");
  EXPECT_EQ(text(genericInstructions(*g, {4, 3}, kPi, 1, 0), 0), "Go down the stairs. Stop there.");
}

class SceneWorld : public fx::TempDirTest {
 protected:
  SceneWorldOptions options() const {
    SceneWorldOptions o;
    o.scene = kHouse + "/house.glb";
    o.graph = kHouse + "/connectivity.json";
    o.name = "scene-x";
    o.seed = 4;
    o.r2r_paths = 6;
    o.rxr_paths = 3;
    return o;
  }
};

TEST_F(SceneWorld, WritesAWorldThatLoads) {
  const SceneWorldSummary s = writeSceneWorld(options(), path("w"));
  EXPECT_EQ(s.name, "scene-x");
  EXPECT_EQ(s.r2r, 6);
  EXPECT_EQ(s.rxr, 3);
  EXPECT_EQ(s.textures, 0);  // a GLB carries its own
  EXPECT_EQ(readFileText(path("w/house.glb")), readFileText(kHouse + "/house.glb"));
  const World w = loadWorld(path("w"));
  EXPECT_EQ(w.name(), "scene-x");
  EXPECT_EQ(w.graph->includedCount(), s.nodes);
  EXPECT_EQ(w.graph->edgeCount(), s.edges);
  EXPECT_TRUE(w.objects.empty());
  EXPECT_EQ(w.spec.provenance.at("instructions"), "generic (no objects)");
  EXPECT_EQ(w.spec.provenance.at("seed"), "4");
  const auto r2r = loadEpisodes(w.episodesPath("val_unseen_r2r"));
  EXPECT_EQ(r2r.size(), 18u);  // three instructions a path
  for (const Episode& e : r2r) {
    EXPECT_EQ(e.scan, "scene-x");
    EXPECT_THAT(e.instruction, ::testing::MatchesRegex("[A-Z].*(metres?|stairs).*\\."));
  }
  const auto rxr = loadEpisodes(w.episodesPath("val_unseen_rxr"));
  ASSERT_EQ(rxr.size(), 3u);
  EXPECT_EQ(rxr[0].split, "val_unseen");
}

// A scan id never has a '_' (agents split "<scan>_<viewpoint>" feature keys): the mesh's stem
// gives the name with '-' for it, and a --name with one is refused.
TEST_F(SceneWorld, TheNameHasNoUnderscore) {
  fs::create_directories(path("in"));
  fs::copy_file(kHouse + "/house.glb", path("in/small_house.glb"));
  SceneWorldOptions o = options();
  o.scene = path("in/small_house.glb");
  o.name.clear();
  EXPECT_EQ(writeSceneWorld(o, path("w")).name, "small-house");
  EXPECT_EQ(loadWorld(path("w")).name(), "small-house");
  o.name = "small_house";
  EXPECT_THROW(writeSceneWorld(o, path("w2")), InputError);
  EXPECT_FALSE(fs::exists(path("w2")));
}

TEST_F(SceneWorld, TheSameInputsGiveTheSameBytes) {
  writeSceneWorld(options(), path("a"));
  writeSceneWorld(options(), path("b"));
  for (const char* f : {"world.yaml", "connectivity.json", "episodes/val_unseen_r2r.json",
                        "episodes/val_unseen_rxr.json"}) {
    EXPECT_EQ(readFileText(path("a/") + f), readFileText(path("b/") + f)) << f;
  }
  SceneWorldOptions other = options();
  other.seed = 5;
  writeSceneWorld(other, path("c"));
  EXPECT_NE(readFileText(path("a/episodes/val_unseen_r2r.json")),
            readFileText(path("c/episodes/val_unseen_r2r.json")));
  // No paths asked for: no episode sets.
  SceneWorldOptions none = options();
  none.r2r_paths = 0;
  none.rxr_paths = 0;
  writeSceneWorld(none, path("d"));
  EXPECT_TRUE(loadWorld(path("d")).spec.episodes.empty());
  EXPECT_FALSE(fs::exists(path("d/episodes/val_unseen_r2r.json")));
}

TEST_F(SceneWorld, AnObjsMaterialFilesAndTexturesAreCopied) {
  fs::create_directories(path("scene/mat/tex"));
  std::ofstream(path("scene/room.obj"))
      << "mtllib mat/room.mtl\nv 0 0 0\nv 8 0 0\nv 8 6 0\nv 0 6 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
         "vt 0 1\nusemtl floor\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
  std::ofstream(path("scene/mat/room.mtl"))
      << "newmtl floor\nKd 0.5 0.5 0.5\nmap_Kd mat/tex/wood.png\n";
  std::ofstream(path("scene/mat/tex/wood.png")) << "not really a png";
  std::ofstream(path("scene/g.json")) << writeConnectivity(fx::makeRecords(
      {{1, 1, 1.5}, {3, 1, 1.5}, {5, 1, 1.5}, {7, 1, 1.5}, {7, 3, 1.5}, {7, 5, 1.5}},
      {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}}));
  SceneWorldOptions o;
  o.scene = path("scene/room.obj");
  o.graph = path("scene/g.json");
  o.r2r_paths = 2;
  o.rxr_paths = 0;
  const SceneWorldSummary s = writeSceneWorld(o, path("w"));
  EXPECT_EQ(s.name, "room");  // the mesh file's stem
  EXPECT_EQ(s.nodes, 6);
  EXPECT_EQ(s.textures, 2);
  EXPECT_EQ(readFileText(path("w/mat/room.mtl")), readFileText(path("scene/mat/room.mtl")));
  EXPECT_EQ(readFileText(path("w/mat/tex/wood.png")), "not really a png");
  EXPECT_EQ(readFileText(path("w/room.obj")), readFileText(path("scene/room.obj")));
}

TEST_F(SceneWorld, MissingOrBadInputNamesTheFile) {
  SceneWorldOptions o = options();
  o.scene = path("absent.glb");
  EXPECT_EQ(fx::inputErrorOf([&] { writeSceneWorld(o, path("w")); }),
            path("absent.glb") + ": no such mesh file");
  o = options();
  o.graph = path("absent.json");
  EXPECT_EQ(fx::inputErrorOf([&] { writeSceneWorld(o, path("w")); }),
            path("absent.json") + ": no such connectivity file");
  std::ofstream(path("bad.json")) << "[{\"image_id\": 3}]";
  o.graph = path("bad.json");
  EXPECT_THAT(fx::inputErrorOf([&] { writeSceneWorld(o, path("w")); }),
              HasSubstr(path("bad.json")));
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
