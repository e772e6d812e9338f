#include "bridge/run/robustness.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bridge/episode/record.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(NoiseSweeps, ParseAddsTheNoiseFreeLevelAndNamesBadText) {
  const NoiseSweep s = parseNoiseSweep("actuation=0.5,2");
  EXPECT_EQ(s.model, "actuation");
  EXPECT_EQ(s.levels, (std::vector<double>{0.0, 0.5, 2.0}));
  EXPECT_EQ(parseNoiseSweep("drift=0,1").levels, (std::vector<double>{0.0, 1.0}));
  EXPECT_THROW(parseNoiseSweep("actuation"), InputError);
  EXPECT_THROW(parseNoiseSweep("actuation=1,1"), InputError);
  EXPECT_THROW(parseNoiseSweep("actuation=-1"), InputError);
  EXPECT_THROW(parseNoiseSweep("actuation=x"), InputError);
  EXPECT_EQ(levelName("none", 0.0), "none-0");
  EXPECT_EQ(levelName("slip", 0.5), "slip-0.5");
}

class RobustnessLevels : public navbridge::testing::TempDirTest {
 protected:
  // A run folder of one seed: episode i succeeds when success[i] (continuous and discrete).
  std::string seedRun(const std::string& name, const std::vector<double>& success) const {
    const std::string dir = path(name);
    fs::create_directories(dir);
    std::ofstream out(dir + "/episodes.jsonl");
    for (std::size_t i = 0; i < success.size(); ++i) {
      EpisodeRecord r;
      r.instr_id = std::to_string(i) + "_0";
      r.scan = "house";
      r.agent = "oracle";
      r.discrete.success = r.continuous.success = success[i];
      r.continuous.spl = 0.5 * success[i];
      r.continuous.collisions = static_cast<int>(i);
      out << recordToJson(r) << "\n";
    }
    return dir;
  }
};

TEST_F(RobustnessLevels, MeanOverEpisodesOfTheMeanOverSeedsWithADeterministicInterval) {
  const std::vector<std::string> dirs = {seedRun("s1", {1, 1, 0, 0, 1, 0, 1, 1, 0, 1}),
                                         seedRun("s2", {1, 0, 0, 1, 1, 1, 0, 1, 0, 0})};
  const RobustnessRow row = aggregateLevel(dirs, 500, 7);
  EXPECT_EQ(row.seeds, 2);
  EXPECT_EQ(row.episodes, 10);
  // Per episode over seeds: 1, .5, 0, .5, 1, .5, .5, 1, 0, .5 -> 0.55.
  const MetricEstimate& s = row.metrics.at("success");
  EXPECT_DOUBLE_EQ(s.mean, 0.55);
  EXPECT_DOUBLE_EQ(row.metrics.at("discrete_success").mean, 0.55);
  EXPECT_DOUBLE_EQ(row.metrics.at("spl").mean, 0.275);
  EXPECT_DOUBLE_EQ(row.metrics.at("collisions").mean, 4.5);
  EXPECT_LE(s.lo, s.mean);
  EXPECT_GE(s.hi, s.mean);
  EXPECT_LT(s.lo, s.hi);
  // The same seed gives the same interval; the draws are pinned (portable, sim/core/rng.h).
  const RobustnessRow again = aggregateLevel(dirs, 500, 7);
  EXPECT_EQ(again.metrics.at("success").lo, s.lo);
  EXPECT_EQ(again.metrics.at("success").hi, s.hi);
  EXPECT_DOUBLE_EQ(s.lo, 0.35);
  EXPECT_DOUBLE_EQ(s.hi, 0.75);
}

TEST_F(RobustnessLevels, TableFilesHoldEveryRowAndMetric) {
  RobustnessRow row = aggregateLevel({seedRun("s1", {1, 0})}, 100, 1);
  row.curve = "physics/vlnce";
  row.model = "none";
  writeRobustnessTable({row}, path("out"));
  const std::string csv = readFileText(path("out") + "/robustness.csv");
  EXPECT_THAT(csv, HasSubstr("physics/vlnce"));
  EXPECT_THAT(csv, HasSubstr("success"));
  const Json j = parseJson(readFileText(path("out") + "/robustness.json"), "robustness.json");
  ASSERT_TRUE(j.is_array() || j.is_object());
  EXPECT_THAT(j.dump(), HasSubstr("\"discrete_ndtw\""));
}

}  // namespace
}  // namespace navbridge::bridge
