// Tests of bridge/run/robustness_sweep: the plan of runs, the noise of each run, running it
// through a runner (a fake here, which writes records whose success depends on the noise),
// resuming, and the rows of the table.

#include "bridge/run/robustness_sweep.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bridge/episode/record.h"
#include "sim/core/error.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::inputErrorOf;
using ::testing::HasSubstr;

const std::string kHouse = navbridge::testing::sourceDir() + "/worlds/house0001";
const std::string kVlnce = navbridge::testing::sourceDir() + "/configs/robots/vlnce.yaml";

std::string runName(const RobustnessRun& r) {
  return r.model + "@" + std::to_string(r.level) + "#" + std::to_string(r.seed);
}

TEST(RobustnessRuns, BaselineThenEachSweepsNonzeroLevelsForEverySeed) {
  const std::vector<NoiseSweep> sweeps = {{"actuation", {0.0, 1.0, 2.0}}, {"drift", {0.0, 0.5}}};
  const std::vector<RobustnessRun> runs = robustnessRuns(sweeps, 3);
  std::vector<std::string> names;
  for (const auto& r : runs) names.push_back(runName(r));
  EXPECT_THAT(names, ::testing::ElementsAre(
                         "none@0.000000#1", "none@0.000000#2", "none@0.000000#3",
                         "actuation@1.000000#1", "actuation@1.000000#2", "actuation@1.000000#3",
                         "actuation@2.000000#1", "actuation@2.000000#2", "actuation@2.000000#3",
                         "drift@0.500000#1", "drift@0.500000#2", "drift@0.500000#3"));
  EXPECT_EQ(robustnessRuns({}, 2).size(), 2u);
}

RobustnessSettings houseSettings(const std::string& out) {
  RobustnessSettings s;
  s.eval.worlds = {kHouse};
  s.eval.episode_sets = {"val_seen_r2r"};
  s.eval.agent = "oracle";
  s.eval.quiet = true;
  s.modes = {"kinematic"};
  s.robots = {kVlnce};
  s.sweeps = {"actuation=2,4", "drift=1"};
  s.seeds = 2;
  s.out = out;
  return s;
}

TEST(PlanRobustness, ParsesTheSweepsAndCountsTheRunsOfEveryCurve) {
  RobustnessSettings s = houseSettings("out");
  s.modes = {"kinematic", "physics"};
  const RobustnessPlan plan = planRobustness(s);
  ASSERT_EQ(plan.sweeps.size(), 2u);
  EXPECT_EQ(plan.sweeps[0].model, "actuation");
  EXPECT_THAT(plan.sweeps[0].levels, ::testing::ElementsAre(0.0, 2.0, 4.0));
  EXPECT_EQ(plan.runs.size(), 2u + 2 * 2 + 1 * 2);
  EXPECT_EQ(plan.total(), plan.runs.size() * 2);
  // No --noise: the LoCoBot magnitudes.
  EXPECT_EQ(plan.base.along_m.sigma, locobotNoise().along_m.sigma);
  EXPECT_EQ(plan.base.drift_rad_per_m, locobotNoise().drift_rad_per_m);
}

TEST(PlanRobustness, BadSettingsNameTheOption) {
  auto error = [](auto change) {
    RobustnessSettings s = houseSettings("out");
    change(s);
    return inputErrorOf([&] { planRobustness(s); });
  };
  EXPECT_THAT(error([](auto& s) { s.seeds = 0; }), HasSubstr("--seeds: must be at least 1"));
  EXPECT_THAT(error([](auto& s) { s.eval.shard = "1/2"; }), HasSubstr("--shard"));
  EXPECT_THAT(error([](auto& s) { s.sweeps = {"wind=1"}; }),
              HasSubstr("unknown noise model 'wind'"));
  EXPECT_THAT(error([](auto& s) { s.sweeps = {"actuation"}; }), HasSubstr("--sweep"));
  EXPECT_THAT(error([](auto& s) {
                s.modes = {"kinematic", "teleport"};
              }),
              HasSubstr("--mode: robustness needs a body: kinematic or physics, got teleport"));
  EXPECT_THAT(error([](auto& s) { s.eval.noise = "/nonexistent/noise.yaml"; }),
              HasSubstr("/nonexistent/noise.yaml"));
}

TEST(RobustnessNoise, OnlyTheSweptModelIsOnAtItsLevel) {
  const NoiseConfig base = locobotNoise();
  const NoiseConfig n = robustnessNoise(base, {"drift", 2.5, 1});
  EXPECT_EQ(n.drift, 2.5);
  EXPECT_EQ(n.actuation, 0.0);
  EXPECT_EQ(n.slip, 0.0);
  EXPECT_EQ(n.localisation, 0.0);
  EXPECT_EQ(n.start, 0.0);
  EXPECT_EQ(n.drift_rad_per_m, base.drift_rad_per_m);  // magnitudes are kept
  EXPECT_EQ(n.along_m.sigma, base.along_m.sigma);
  EXPECT_TRUE(robustnessNoise(base, {"none", 0.0, 3}).off());
}

TEST(RobustnessRunDir, FollowsTheLayout) {
  EXPECT_EQ(robustnessRunDir("out", "physics", "fetch", {"none", 0.0, 2}),
            (fs::path("out") / "runs" / "physics-fetch" / "none-0" / "seed-2").string());
  EXPECT_EQ(robustnessRunDir("out", "kinematic", "vlnce", {"actuation", 0.5, 1}),
            (fs::path("out") / "runs" / "kinematic-vlnce" / "actuation-0.5" / "seed-1").string());
}

// A runner that records its calls and writes a finished run: records of the first two episodes
// with success 1 / (1 + the swept multiplier) for seed 1 and half that for seed 2.
struct FakeRunner {
  struct Call {
    std::string dir;
    std::uint64_t seed;
    NoiseConfig noise;
    bool resume;
    bool progress;
  };
  std::vector<Call> calls;

  RobustnessRunner runner() {
    return [this](const EvalSetup& setup, EvalOptions options, const std::string& dir) {
      calls.push_back({dir, options.seed, options.bridge.noise, options.resume, options.progress});
      const NoiseConfig& n = options.bridge.noise;
      const double level = n.actuation + n.slip + n.drift + n.localisation + n.start;
      fs::create_directories(dir);
      std::ofstream records(fs::path(dir) / "episodes.jsonl");
      for (std::size_t i = 0; i < 2; ++i) {
        EpisodeRecord r;
        r.instr_id = setup.episodes.at(i).instr_id;
        r.scan = setup.episodes.at(i).scan;
        r.mode = BridgeMode::kKinematic;
        r.continuous.success = (options.seed == 1 ? 1.0 : 0.5) / (1.0 + level);
        records << recordToJson(r) << "\n";
      }
      std::ofstream(fs::path(dir) / "summary.json") << "{}\n";
    };
  }
};

class RunRobustness : public navbridge::testing::TempDirTest {};

TEST_F(RunRobustness, RunsThePlanInOrderAndAggregatesEachLevel) {
  const RobustnessPlan plan = planRobustness(houseSettings(path("rob")));
  FakeRunner fake;
  const std::vector<RobustnessRow> rows = runRobustness(plan, fake.runner());

  ASSERT_EQ(fake.calls.size(), plan.total());
  ASSERT_EQ(fake.calls.size(), 8u);
  for (std::size_t k = 0; k < plan.runs.size(); ++k) {
    SCOPED_TRACE(k);
    const RobustnessRun& r = plan.runs[k];
    EXPECT_EQ(fake.calls[k].dir, robustnessRunDir(path("rob"), "kinematic", "vlnce", r));
    EXPECT_EQ(fake.calls[k].seed, static_cast<std::uint64_t>(r.seed));
    const NoiseConfig want = robustnessNoise(plan.base, r);
    EXPECT_EQ(fake.calls[k].noise.actuation, want.actuation);
    EXPECT_EQ(fake.calls[k].noise.drift, want.drift);
    EXPECT_FALSE(fake.calls[k].resume);
    EXPECT_FALSE(fake.calls[k].progress);  // quiet
  }

  // One row per (model, level) in table order: the noise-free row first, then the sweeps in
  // --sweep order, each by level.
  ASSERT_EQ(rows.size(), 4u);
  const std::vector<std::pair<std::string, double>> keys = {
      {"none", 0.0}, {"actuation", 2.0}, {"actuation", 4.0}, {"drift", 1.0}};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(rows[k].curve, "kinematic/vlnce");
    EXPECT_EQ(rows[k].model, keys[k].first);
    EXPECT_EQ(rows[k].level, keys[k].second);
    EXPECT_EQ(rows[k].seeds, 2);
    EXPECT_EQ(rows[k].episodes, 2);
    EXPECT_EQ(rows[k].runs.size(), 2u);
    EXPECT_EQ(rows[k].runs.back(),
              "runs/kinematic-vlnce/" + levelName(keys[k].first, keys[k].second) + "/seed-2");
    // Each episode's mean over the two seeds: 0.75 / (1 + level).
    EXPECT_DOUBLE_EQ(rows[k].metrics.at("success").mean, 0.75 / (1.0 + keys[k].second));
  }

  const std::string text = robustnessTableText(rows);
  EXPECT_THAT(text, ::testing::StartsWith("curve "));
  EXPECT_THAT(text,
              HasSubstr("\nkinematic/vlnce        none                0   0.750 [0.750, 0.750]"));
  EXPECT_LT(text.find(" none "), text.find(" actuation "));
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 5);
}

TEST_F(RunRobustness, CurvesRunModeByModeThenRobotByRobot) {
  RobustnessSettings settings = houseSettings(path("rob"));
  settings.modes = {"physics", "kinematic"};
  settings.robots = {kVlnce, navbridge::testing::sourceDir() + "/configs/robots/fetch.yaml"};
  settings.sweeps = {"slip=1"};
  settings.seeds = 1;
  const RobustnessPlan plan = planRobustness(settings);
  FakeRunner fake;
  const std::vector<RobustnessRow> rows = runRobustness(plan, fake.runner());
  std::vector<std::string> dirs;
  for (const auto& c : fake.calls) dirs.push_back(fs::path(c.dir).lexically_relative(path("rob")));
  EXPECT_THAT(dirs,
              ::testing::ElementsAre(
                  "runs/physics-vlnce/none-0/seed-1", "runs/physics-vlnce/slip-1/seed-1",
                  "runs/physics-fetch/none-0/seed-1", "runs/physics-fetch/slip-1/seed-1",
                  "runs/kinematic-vlnce/none-0/seed-1", "runs/kinematic-vlnce/slip-1/seed-1",
                  "runs/kinematic-fetch/none-0/seed-1", "runs/kinematic-fetch/slip-1/seed-1"));
  std::vector<std::string> curves;
  for (const auto& r : rows) curves.push_back(r.curve + " " + r.model);
  EXPECT_THAT(curves, ::testing::ElementsAre("kinematic/fetch none", "kinematic/fetch slip",
                                             "kinematic/vlnce none", "kinematic/vlnce slip",
                                             "physics/fetch none", "physics/fetch slip",
                                             "physics/vlnce none", "physics/vlnce slip"));
}

TEST_F(RunRobustness, ResumeSkipsRunsWithASummaryAndRerunsTheOthers) {
  RobustnessSettings settings = houseSettings(path("rob"));
  FakeRunner first;
  const std::vector<RobustnessRow> before = runRobustness(planRobustness(settings), first.runner());
  const RobustnessRun lost{"actuation", 4.0, 2};
  const std::string lost_dir = robustnessRunDir(path("rob"), "kinematic", "vlnce", lost);
  fs::remove(fs::path(lost_dir) / "summary.json");

  settings.resume = true;
  FakeRunner again;
  const std::vector<RobustnessRow> after = runRobustness(planRobustness(settings), again.runner());
  ASSERT_EQ(again.calls.size(), 1u);
  EXPECT_EQ(again.calls[0].dir, lost_dir);
  EXPECT_EQ(again.calls[0].seed, 2u);
  EXPECT_EQ(again.calls[0].noise.actuation, 4.0);
  EXPECT_TRUE(again.calls[0].resume);
  // The kept runs still count.
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t k = 0; k < after.size(); ++k) {
    EXPECT_EQ(after[k].seeds, 2);
    EXPECT_EQ(after[k].metrics.at("success").mean, before[k].metrics.at("success").mean);
  }
}

TEST_F(RunRobustness, OtherMpiRanksOnlyRun) {
  FakeRunner fake;
  const std::vector<RobustnessRow> rows =
      runRobustness(planRobustness(houseSettings(path("rob"))), fake.runner(), /*lead=*/false);
  EXPECT_EQ(fake.calls.size(), 8u);
  EXPECT_TRUE(rows.empty());
}

}  // namespace
}  // namespace navbridge::bridge
