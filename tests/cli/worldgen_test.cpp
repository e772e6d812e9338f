// End-to-end tests of `navbridge worldgen` and `navbridge sample`: help, bad options (exit 2
// with a message naming the option), bit-identical output for one seed, and sampling on a world
// with and without objects.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bridge/graph/episodes.h"
#include "bridge/world/world.h"
#include "sim/core/json_input.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

std::string nb() { return navbridge::testing::navbridgeCommand(); }

class WorldgenCli : public navbridge::testing::TempDirTest {
 protected:
  navbridge::testing::CommandResult worldgen(const std::string& args) const {
    return runCommand(nb() + " worldgen " + args);
  }
};

TEST_F(WorldgenCli, HelpExplainsTheOptions) {
  const auto r = worldgen("--help");
  EXPECT_EQ(r.status, 0);
  for (const char* s : {"--seed", "--out", "--floors", "--rooms", "--r2r", "--rxr", "--split",
                        "docs/worldgen.md"}) {
    EXPECT_THAT(r.output, HasSubstr(s));
  }
  const auto s = runCommand(nb() + " sample --help");
  EXPECT_EQ(s.status, 0);
  for (const char* k : {"--world", "--count", "--style", "--seed", "--out"}) {
    EXPECT_THAT(s.output, HasSubstr(k));
  }
}

TEST_F(WorldgenCli, BadOptionsExitTwoWithAMessage) {
  const std::string out = " --out " + shellQuote(path("w"));
  struct Case {
    std::string args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"--seed 1 --rooms 3-20" + out, "--rooms"},
      {"--seed 1 --rooms many" + out, "expected MIN-MAX"},
      {"--seed 1 --rooms 9-6" + out, "--rooms"},
      {"--seed 1 --floors 3" + out, "--floors"},
      {"--seed -4" + out, "--seed"},
      {"--seed 99999999999" + out, "--seed"},
      {"--seed 1 --split later" + out, "--split"},
      {"--seed 1", "--out"},
      {"--seed 1 --name a/b" + out, "--name"},
      // A '_' breaks agents that split "<scan>_<viewpoint>" feature keys.
      {"--seed 1 --name house_7" + out, "--name: 'house_7' contains '_'"},
  };
  for (const Case& c : cases) {
    const auto r = worldgen(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
  }
}

TEST_F(WorldgenCli, SameSeedGivesIdenticalFiles) {
  const std::string args = "--seed 9 --floors 2 --rooms 6-8 --r2r 12 --rxr 6 --out ";
  ASSERT_EQ(worldgen(args + shellQuote(path("a"))).status, 0);
  const auto r = worldgen(args + shellQuote(path("b")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("house0009"));
  int files = 0;
  for (const auto& f : fs::recursive_directory_iterator(path("a"))) {
    if (!f.is_regular_file()) continue;
    ++files;
    const fs::path rel = fs::relative(f.path(), path("a"));
    EXPECT_TRUE(readFileText(f.path().string()) == readFileText((path("b") / rel).string()))
        << rel << " differs";
  }
  EXPECT_EQ(files, 8);  // world.yaml, house.glb, connectivity, objects, 4 episode files
  const bridge::World w = bridge::loadWorld(path("a"));
  EXPECT_EQ(w.name(), "house0009");
  EXPECT_EQ(w.spec.provenance.at("seed"), "9");
}

TEST_F(WorldgenCli, AnExistingWorldOrFolderIsNeverReplaced) {
  const std::string args = "--seed 9 --rooms 6-8 --r2r 2 --rxr 1 --quiet --out ";
  fs::create_directories(path("taken"));
  std::ofstream(path("taken/world.yaml")) << "mine";
  auto r = worldgen(args + shellQuote(path("taken")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--out: " + path("taken") +
                                  " exists and is not empty: give a new folder (or remove this "
                                  "one first); an existing world is never replaced"));
  EXPECT_EQ(readFileText(path("taken/world.yaml")), "mine");
  fs::create_directories(path("real"));
  fs::create_symlink(path("real"), path("link"));
  r = worldgen(args + shellQuote(path("link")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("link") + " is a symbolic link"));
  EXPECT_TRUE(fs::is_empty(path("real")));
  r = runCommand(nb() + " worldgen --from-scene " + shellQuote(path("none.glb")) + " --graph " +
                 shellQuote(path("none.json")) + " --out " + shellQuote(path("taken")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("exists and is not empty"));
  // An empty folder is fine.
  fs::create_directories(path("empty"));
  r = worldgen(args + shellQuote(path("empty")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(path("empty/world.yaml")));
}

TEST_F(WorldgenCli, SampleWritesEpisodesWithAndWithoutObjects) {
  ASSERT_EQ(worldgen("--seed 3 --rooms 7-9 --r2r 5 --rxr 5 --out " + shellQuote(path("w"))).status,
            0);
  const auto r2r =
      runCommand(nb() + " sample --world " + shellQuote(path("w")) +
                 " --count 25 --style r2r --seed 4 --out " + shellQuote(path("r2r.json")));
  ASSERT_EQ(r2r.status, 0) << r2r.output;
  const auto eps = bridge::loadEpisodes(path("r2r.json"));
  EXPECT_EQ(eps.size(), 75u);
  for (const auto& e : eps) EXPECT_FALSE(e.instruction.empty());
  const auto rxr = runCommand(nb() + " sample --world " + shellQuote(path("w")) +
                              " --count 10 --style rxr --seed 4 --split val_unseen --first-id 500"
                              " --out " +
                              shellQuote(path("rxr.json")));
  ASSERT_EQ(rxr.status, 0) << rxr.output;
  const auto rxr_eps = bridge::loadEpisodes(path("rxr.json"));
  ASSERT_EQ(rxr_eps.size(), 10u);
  EXPECT_EQ(rxr_eps[0].instr_id, "500");
  EXPECT_EQ(rxr_eps[0].split, "val_unseen");
  EXPECT_EQ(rxr_eps[0].language, "en-US");
  // The same options give the same file.
  ASSERT_EQ(runCommand(nb() + " sample --world " + shellQuote(path("w")) +
                       " --count 10 --style rxr --seed 4 --split val_unseen --first-id 500"
                       " --out " +
                       shellQuote(path("rxr2.json")))
                .status,
            0);
  EXPECT_EQ(readFileText(path("rxr.json")), readFileText(path("rxr2.json")));

  // A world without objects.json: the same paths, empty instructions.
  fs::create_directories(path("bare"));
  fs::copy_file(path("w/connectivity.json"), path("bare/connectivity.json"));
  fs::copy_file(path("w/house.glb"), path("bare/house.glb"));
  std::ofstream(path("bare/world.yaml"))
      << "name: bare\nmesh: house.glb\nconnectivity: connectivity.json\n";
  const auto bare =
      runCommand(nb() + " sample --world " + shellQuote(path("bare")) +
                 " --count 5 --style r2r --seed 4 --out " + shellQuote(path("bare.json")));
  ASSERT_EQ(bare.status, 0) << bare.output;
  EXPECT_THAT(bare.output, HasSubstr("empty instructions"));
  const Json j = parseJson(readFileText(path("bare.json")), "bare.json");
  ASSERT_EQ(j.size(), 5u);
  for (const auto& rec : j) {
    ASSERT_EQ(rec["instructions"].size(), 3u);
    for (const auto& ins : rec["instructions"]) EXPECT_EQ(ins.get<std::string>(), "");
  }
}

TEST_F(WorldgenCli, SampleRejectsBadInput) {
  const auto missing =
      runCommand(nb() + " sample --world " + shellQuote(path("nowhere")) +
                 " --count 5 --style r2r --seed 1 --out " + shellQuote(path("x.json")));
  EXPECT_EQ(missing.status, 2);
  EXPECT_THAT(missing.output, HasSubstr("nowhere"));
  const auto style = runCommand(nb() + " sample --world . --count 5 --style vln --seed 1 --out " +
                                shellQuote(path("x.json")));
  EXPECT_EQ(style.status, 2);
  EXPECT_THAT(style.output, HasSubstr("--style"));
  const auto count = runCommand(nb() + " sample --world . --count 0 --style r2r --seed 1 --out " +
                                shellQuote(path("x.json")));
  EXPECT_EQ(count.status, 2);
  EXPECT_THAT(count.output, HasSubstr("--count"));
}

}  // namespace
}  // namespace navbridge
