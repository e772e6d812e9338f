// End-to-end tests of `navbridge convert`: on every bundled world, for vlnce, locobot and fetch,
// each episode is kept or repaired when `navbridge validate` calls it executable and dropped with
// validate's reason otherwise; the VLN-CE files it writes read back to the episodes it reports;
// bad input exits 2 naming the option or file.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <tuple>

#include "bridge/graph/vlnce_episodes.h"
#include "sim/core/json_input.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

const std::string kWorlds = navbridge::testing::sourceDir() + "/worlds";
const std::string kRobots = navbridge::testing::sourceDir() + "/configs/robots";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

// Every bundled world and the episode sets they have between them.
std::string allWorlds() {
  std::string s;
  for (int i = 1; i <= 5; ++i)
    s += " --world " + shellQuote(kWorlds + "/house000" + std::to_string(i));
  for (const char* set : {"val_seen_r2r", "val_seen_rxr", "val_unseen_r2r", "val_unseen_rxr"})
    s += std::string(" --episode-set ") + set;
  return s;
}

using Key = std::tuple<std::string, std::string, std::string>;  // scan, split, instr_id

std::map<Key, Json> linesByEpisode(const std::string& file) {
  std::map<Key, Json> out;
  for (const Json& j : parseJsonLines(readFileText(file), file)) {
    out[{j.at("scan").get<std::string>(), j.at("split").get<std::string>(),
         j.at("instr_id").get<std::string>()}] = j;
  }
  return out;
}

class ConvertCli : public navbridge::testing::TempDirTest {};

TEST_F(ConvertCli, AgreesWithValidatePerEpisodeOnTheBundledWorldsForThreeBodies) {
  std::map<std::string, int> dropped_per_robot;
  for (const std::string robot : {"vlnce", "locobot", "fetch"}) {
    const std::string robot_file = shellQuote(kRobots + "/" + robot + ".yaml");
    const auto v = runCommand(nb() + " validate --quiet" + allWorlds() + " --robot " + robot_file +
                              " --out " + shellQuote(path("validate_" + robot)));
    ASSERT_EQ(v.status, 0) << v.output;
    const auto c = runCommand(nb() + " convert --quiet" + allWorlds() + " --robot " + robot_file +
                              " --out " + shellQuote(path("convert_" + robot)));
    ASSERT_EQ(c.status, 0) << c.output;
    EXPECT_THAT(c.output, HasSubstr("robot " + robot));
    EXPECT_THAT(c.output, ::testing::ContainsRegex("\ntotal +546 "));

    const auto validated = linesByEpisode(path("validate_" + robot + "/episodes.jsonl"));
    const auto converted = linesByEpisode(path("convert_" + robot + "/episodes.jsonl"));
    ASSERT_EQ(validated.size(), 546u);
    ASSERT_EQ(converted.size(), validated.size());
    std::map<std::string, std::map<std::int64_t, std::string>> ids;  // split -> id -> instr_id
    for (const auto& [key, val] : validated) {
      const Json& con = converted.at(key);
      const std::string status = con.at("status").get<std::string>();
      if (val.at("executable").get<bool>()) {
        EXPECT_TRUE(status == "kept" || status == "repaired") << robot << " " << con.dump();
        ids[std::get<1>(key)][con.at("episode_id").get<std::int64_t>()] = std::get<2>(key);
      } else {
        EXPECT_EQ(status, "dropped") << robot << " " << con.dump();
        EXPECT_EQ(con.at("reason"), val.at("reason")) << robot << " " << con.dump();
        EXPECT_EQ(con.at("first_failing_edge"), val.at("first_failing_edge"));
        ++dropped_per_robot[robot];
      }
    }
    // Each split's file holds exactly the kept and repaired episodes, by their ids.
    const Json summary =
        parseJson(readFileText(path("convert_" + robot + "/summary.json")), "summary.json");
    EXPECT_EQ(summary.at("command"), "convert");
    EXPECT_EQ(summary.at("robot"), robot);
    for (const auto& [split, by_id] : ids) {
      const bridge::VlnceEpisodeFile file = bridge::loadVlnceEpisodes(
          path("convert_" + robot + "/" + split + "/" + split + ".json.gz"));
      ASSERT_EQ(file.episodes.size(), by_id.size()) << robot << " " << split;
      for (const auto& e : file.episodes) EXPECT_EQ(by_id.count(e.episode_id), 1u);
      const Json& s = summary.at("by_split").at(split);
      EXPECT_EQ(s.at("kept").get<int>() + s.at("repaired").get<int>(),
                static_cast<int>(by_id.size()));
    }
  }
  // The bundled worlds' stairs stop the low bodies, not the VLN-CE one.
  EXPECT_EQ(dropped_per_robot["vlnce"], 0);
  EXPECT_GT(dropped_per_robot["locobot"], 0);
  EXPECT_GT(dropped_per_robot["fetch"], 0);
}

TEST_F(ConvertCli, EvalRunsTheConvertedEpisodesForGraphAgentsAndTheBodyWalksThemAll) {
  // fetch cannot climb house0002's stairs: its own val_seen_r2r fails some episodes in
  // physics; the episodes convert keeps for it all succeed.
  const std::string world = " --world " + shellQuote(kWorlds + "/house0002");
  const std::string fetch = shellQuote(kRobots + "/fetch.yaml");
  auto r = runCommand(nb() + " convert --quiet" + world + " --episode-set val_seen_r2r --robot " +
                      fetch + " --out " + shellQuote(path("c")));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string eval = nb() + " eval --quiet" + world +
                           " --agent oracle --mode physics --robot " + fetch + " --out ";
  r = runCommand(eval + shellQuote(path("converted")) + " --episodes " +
                 shellQuote(path("c/val_seen_r2r/val_seen_r2r.json.gz")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(eval + shellQuote(path("original")) + " --episode-set val_seen_r2r");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto summary = [&](const std::string& run) {
    return parseJson(readFileText(path(run + "/summary.json")), run);
  };
  const Json converted = summary("converted");
  const Json original = summary("original");
  const Json convert_summary = summary("c");
  EXPECT_EQ(converted.at("episodes"), convert_summary.at("totals").at("kept").get<int>() +
                                          convert_summary.at("totals").at("repaired").get<int>());
  EXPECT_EQ(converted.at("continuous").at("success"), 1.0);
  EXPECT_LT(original.at("continuous").at("success").get<double>(), 1.0);
}

TEST_F(ConvertCli, MatterportLayoutGivesTheSameFilesAsTheWorldFolder) {
  // worlds/house0002 laid out as Matterport3D data: a connectivity folder and a scenes folder.
  namespace fs = std::filesystem;
  fs::create_directories(path("conn"));
  fs::create_directories(path("scenes/house0002"));
  std::ofstream(path("conn/scans.txt")) << "house0002\n";
  fs::copy_file(kWorlds + "/house0002/connectivity.json", path("conn/house0002_connectivity.json"));
  fs::copy_file(kWorlds + "/house0002/house.glb", path("scenes/house0002/house0002.glb"));
  const std::string rest = " --quiet --robot " + shellQuote(kRobots + "/fetch.yaml") +
                           " --episodes " +
                           shellQuote(kWorlds + "/house0002/episodes/val_seen_r2r.json");
  auto r = runCommand(nb() + " convert --connectivity " + shellQuote(path("conn")) + " --scenes " +
                      shellQuote(path("scenes")) + " --scene-up z" + rest + " --out " +
                      shellQuote(path("mp")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(nb() + " convert --world " + shellQuote(kWorlds + "/house0002") + rest +
                 " --out " + shellQuote(path("world")));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string file = "/val_seen_r2r/val_seen_r2r.json.gz";
  EXPECT_EQ(readFileText(path("mp") + file), readFileText(path("world") + file));
  const Json summary = parseJson(readFileText(path("mp/summary.json")), "summary.json");
  EXPECT_GT(summary.at("totals").at("repaired").get<int>(), 0);
}

TEST_F(ConvertCli, ReplacesItsOwnOutputOnlyAndNamesBadOptions) {
  const std::string base = nb() + " convert --quiet --world " + shellQuote(kWorlds + "/house0001") +
                           " --episode-set val_seen_rxr --robot " +
                           shellQuote(kRobots + "/vlnce.yaml") + " --out " + shellQuote(path("o"));
  auto r = runCommand(base);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, ::testing::ContainsRegex("val_seen_rxr +6 +6 +0 +0  -\n"));
  r = runCommand(base);  // its own files: replaced
  EXPECT_EQ(r.status, 0) << r.output;
  // Anything else under an output's name is refused.
  std::ofstream(path("o/summary.json")) << "{\"mine\": true}\n";
  r = runCommand(base);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("summary.json: --out: exists and is not a convert summary"));
  std::filesystem::remove(path("o/summary.json"));
  std::ofstream(path("o/val_seen_rxr/val_seen_rxr.json.gz")) << "not gzip";
  r = runCommand(base);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("val_seen_rxr.json.gz: --out: exists and is not a VLN-CE"));
  std::ofstream(path("file")) << "x";
  r = runCommand(nb() + " convert --world " + shellQuote(kWorlds + "/house0001") +
                 " --episode-set val_seen_rxr --robot " + shellQuote(kRobots + "/vlnce.yaml") +
                 " --out " + shellQuote(path("file")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--out: exists and is not a folder"));

  const std::string bad = nb() + " convert --quiet --world " + shellQuote(kWorlds + "/house0001") +
                          " --robot " + shellQuote(kRobots + "/vlnce.yaml") + " --out " +
                          shellQuote(path("b"));
  r = runCommand(bad + " --episode-set val_seen_rxr --max-detour 0.5");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--max-detour"));
  r = runCommand(bad + " --episode-set val_seen_rxr --repair-radius -1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--repair-radius"));
  r = runCommand(bad);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--episodes/--episode-set: give the episodes to convert"));
  r = runCommand(bad + " --episode-set nope");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("no world given has a set named nope"));

  r = runCommand(nb() + " convert --help");
  EXPECT_EQ(r.status, 0);
  for (const char* s : {"--repair-radius", "--max-detour", "--goal-radius", "--episode-set",
                        "start-not-repairable", "Habitat's y-up"})
    EXPECT_THAT(r.output, HasSubstr(s));
}

}  // namespace
}  // namespace navbridge
