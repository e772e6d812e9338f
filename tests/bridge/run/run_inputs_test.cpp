// Recording a run's inputs in its summary.json (bridge/run/run_inputs.h): the world folders and
// robot files, absolute and normal, the rest of the summary kept, and errors naming the file.

#include "bridge/run/run_inputs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/core/json_input.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
using ::testing::HasSubstr;

class RunInputs : public fx::TempDirTest {
 protected:
  std::string summary(const std::string& text = R"({"episodes": 3, "mode": "physics"})") {
    std::ofstream(path("summary.json")) << text;
    return path("summary.json");
  }
  Json read() const { return parseJson(readFileText(path("summary.json")), "summary.json"); }
};

TEST_F(RunInputs, OneUnnamedRobotIsTheRobotFile) {
  recordRunInputs(summary(), {path("worlds/../worlds/a"), path("b")},
                  {{"", path("r/./vlnce.yaml")}});
  const Json s = read();
  EXPECT_EQ(s["episodes"], 3);  // kept
  EXPECT_EQ(s["mode"], "physics");
  EXPECT_EQ(s["worlds"], Json::array({path("worlds/a"), path("b")}));
  EXPECT_EQ(s["robot_file"], path("r/vlnce.yaml"));
  EXPECT_FALSE(s.contains("robot_files"));
  EXPECT_EQ(readFileText(path("summary.json")).back(), '\n');
}

TEST_F(RunInputs, NamedRobotsAreAMapAndRelativePathsBecomeAbsolute) {
  recordRunInputs(summary(), {"relative/world"},
                  {{"vlnce", "robots/vlnce.yaml"}, {"fetch", "/abs/fetch.yaml"}});
  const Json s = read();
  ASSERT_EQ(s["worlds"].size(), 1u);
  EXPECT_EQ(s["worlds"][0], (fs::current_path() / "relative/world").lexically_normal().string());
  EXPECT_EQ(s["robot_files"]["fetch"], "/abs/fetch.yaml");
  EXPECT_EQ(s["robot_files"]["vlnce"],
            (fs::current_path() / "robots/vlnce.yaml").lexically_normal().string());
  EXPECT_FALSE(s.contains("robot_file"));
}

TEST_F(RunInputs, NoRobotsAndNoWorlds) {
  recordRunInputs(summary(), {}, {});
  const Json s = read();
  EXPECT_EQ(s["worlds"], Json::array());  // --connectivity runs have no world folders
  EXPECT_FALSE(s.contains("robot_file"));
  EXPECT_FALSE(s.contains("robot_files"));
}

TEST_F(RunInputs, AnUnreadableSummaryNamesTheFile) {
  EXPECT_THAT(fx::inputErrorOf([&] { recordRunInputs(path("absent.json"), {}, {}); }),
              HasSubstr(path("absent.json")));
  EXPECT_THAT(fx::inputErrorOf([&] { recordRunInputs(summary("{\"episodes\": "), {}, {}); }),
              HasSubstr(path("summary.json")));
}

TEST(SplitOfFile, IsTheFileNameWithoutItsJsonAndGzipExtensions) {
  EXPECT_EQ(splitOfFile("worlds/house0001/episodes/val_seen_r2r.json"), "val_seen_r2r");
  EXPECT_EQ(splitOfFile("/data/rxr_val_seen_guide.jsonl.gz"), "rxr_val_seen_guide");
  EXPECT_EQ(splitOfFile("train.jsonl"), "train");
  EXPECT_EQ(splitOfFile("paths.v2.json"), "paths.v2");
  EXPECT_EQ(splitOfFile("episodes"), "episodes");
  EXPECT_EQ(splitOfFile(".json"), ".json");  // nothing would be left
}

}  // namespace
}  // namespace navbridge::bridge
