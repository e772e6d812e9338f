#include "bridge/run/robustness.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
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

TEST_F(RobustnessLevels, TheJsonTableReadsBackWithItsSettingsAndRunFolders) {
  RobustnessRow row = aggregateLevel({seedRun("s1", {1, 0, 1})}, 100, 1);
  row.curve = "physics/vlnce";
  row.model = "localisation";
  row.level = 2.0;
  row.runs = {"runs/physics-vlnce/localisation-2/seed-1"};
  RobustnessInfo info;
  info.agent = "oracle";
  info.worlds = {"worlds/house0001"};
  info.modes = {"physics"};
  info.seeds = 1;
  info.command = "navbridge robustness --sweep localisation=2";
  info.sweeps = {{"localisation", {0, 2}, noiseScales(locobotNoise(), "localisation")}};
  writeRobustnessTable({row}, path("out"), info);
  const RobustnessTable t = readRobustnessTable(path("out"));
  ASSERT_TRUE(t.has_info);
  EXPECT_EQ(t.info.agent, "oracle");
  EXPECT_EQ(t.info.worlds, info.worlds);
  EXPECT_EQ(t.info.command, info.command);
  ASSERT_EQ(t.info.sweeps.size(), 1u);
  EXPECT_EQ(t.info.sweeps[0].levels, (std::vector<double>{0, 2}));
  EXPECT_DOUBLE_EQ(t.info.sweeps[0].scales[0].per_level, 0.2);
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0].runs, row.runs);
  EXPECT_EQ(t.rows[0].metrics.at("success").mean, row.metrics.at("success").mean);
  EXPECT_EQ(t.rows[0].metrics.at("success").lo, row.metrics.at("success").lo);
  // The CSV keeps full precision: 2/3, not 0.666667.
  EXPECT_THAT(readFileText(path("out") + "/robustness.csv"), HasSubstr("0.6666666666666666"));
  const Json j = parseJson(readFileText(path("out") + "/robustness.json"), "robustness.json");
  EXPECT_EQ(j["rows"][0]["noise"], "σ x,y 0.4 m, σ yaw 10°");
}

TEST(RobustnessTable, RowsSortBaselineFirstThenModelsInSweepOrder) {
  std::vector<RobustnessRow> rows;
  for (const auto& [curve, model, level] :
       std::vector<std::tuple<std::string, std::string, double>>{
           {"physics/a", "actuation", 2},
           {"kinematic/a", "localisation", 1},
           {"kinematic/a", "none", 0},
           {"kinematic/a", "actuation", 1},
           {"kinematic/a", "localisation", 0.5},
           {"physics/a", "none", 0}}) {
    RobustnessRow r;
    r.curve = curve;
    r.model = model;
    r.level = level;
    rows.push_back(r);
  }
  sortRobustnessRows(rows, {"localisation", "actuation"});
  std::vector<std::string> order;
  for (const auto& r : rows) order.push_back(r.curve + " " + levelName(r.model, r.level));
  EXPECT_EQ(order,
            (std::vector<std::string>{"kinematic/a none-0", "kinematic/a localisation-0.5",
                                      "kinematic/a localisation-1", "kinematic/a actuation-1",
                                      "physics/a none-0", "physics/a actuation-2"}));
}

TEST(NoiseScales, ThePhysicalMagnitudesOfEachModelAtALevel) {
  const NoiseConfig base = locobotNoise();
  EXPECT_EQ(noiseLevelText(noiseScales(base, "localisation"), 2.0), "σ x,y 0.4 m, σ yaw 10°");
  EXPECT_EQ(noiseLevelText(noiseScales(base, "actuation"), 1.0),
            "σ along/step 0.077 m, σ yaw/step 3.61°");
  EXPECT_EQ(noiseLevelText(noiseScales(base, "drift"), 2.0), "drift 9.2°/m");
  EXPECT_EQ(noiseLevelText(noiseScales(base, "start"), 1.0), "radius 0.5 m, σ yaw 10°");
  EXPECT_EQ(noiseLevelText(noiseScales(base, "slip"), 0.5), "σ velocity 2.5 %");
  EXPECT_EQ(noiseLevelText(noiseScales(base, "slip"), 0.0), "no noise");
  EXPECT_THROW(noiseScales(base, "wind"), InputError);
}

}  // namespace
}  // namespace navbridge::bridge
