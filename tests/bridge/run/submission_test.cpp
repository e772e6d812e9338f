// The R2R submission of an eval run (bridge/run/submission.h): one entry per localised node with
// the body's heading at the end of each action, read back by loadPredictions, and the refusal
// to replace a file that is not a submission.

#include "bridge/run/submission.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bridge/graph/episodes.h"
#include "sim/core/json_input.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
using ::testing::HasSubstr;

// Two actions of 0.6 s and 0.3 s: samples every 0.25 s and at each action's end.
EpisodeRecord twoActions() {
  EpisodeRecord r;
  r.instr_id = "7_1";
  r.scan = "house";
  r.discrete_path = {"a", "b", "b"};
  ActionRecord first;
  first.sim_time_s = 0.6;
  ActionRecord second;
  second.sim_time_s = 0.3;
  r.actions = {first, second};
  for (const auto& [t, h] : std::vector<std::pair<double, double>>{
           {0.0, 0.1}, {0.25, 0.2}, {0.5, 0.3}, {0.6, 0.4}, {0.85, 0.5}, {0.9, 0.6}}) {
    r.trajectory.push_back({t, Eigen::Vector3d::Zero(), h});
  }
  return r;
}

class Submission : public fx::TempDirTest {
 protected:
  // A run folder holding `records`.
  std::string run(const std::vector<EpisodeRecord>& records) {
    fs::create_directories(path("run"));
    std::ofstream f(path("run/episodes.jsonl"));
    for (const auto& r : records) f << recordToJson(r) << "\n";
    return path("run");
  }
};

TEST_F(Submission, OneEntryPerLocalisedNodeWithTheHeadingAtEachActionsEnd) {
  EpisodeRecord teleport;
  teleport.instr_id = "10_0";
  teleport.discrete_path = {"s", "t", "u"};
  teleport.actions.resize(2);  // no simulated time: one sample per action's end
  for (double h : {1.0, 2.0, 3.0}) teleport.trajectory.push_back({0.0, {0, 0, 0}, h});
  const Json j = parseJson(submissionJson({twoActions(), teleport}), "submission");
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["instr_id"], "7_1");
  EXPECT_EQ(j[0]["trajectory"], Json::parse(R"([["a", 0.1, 0.0], ["b", 0.4, 0.0],
                                                ["b", 0.6, 0.0]])"));
  EXPECT_EQ(j[1]["trajectory"], Json::parse(R"([["s", 1.0, 0.0], ["t", 2.0, 0.0],
                                                ["u", 3.0, 0.0]])"));
  // What score and validate read.
  std::ofstream(path("sub.json")) << submissionJson({twoActions(), teleport});
  const auto predictions = loadPredictions(path("sub.json"));
  ASSERT_EQ(predictions.size(), 2u);
  EXPECT_EQ(predictions[0].viewpoints, (std::vector<std::string>{"a", "b", "b"}));
  EXPECT_EQ(predictions[1].instr_id, "10_0");
}

TEST_F(Submission, ReplacesASubmissionButNothingElse) {
  const std::string dir = run({twoActions()});
  std::ofstream(path("notes.json")) << "[1, 2, 3]";
  EXPECT_THAT(fx::inputErrorOf([&] { exportSubmission(dir, path("notes.json")); }),
              HasSubstr(path("notes.json") + ": exists and is not an R2R submission"));
  EXPECT_EQ(readFileText(path("notes.json")), "[1, 2, 3]");
  fs::create_directories(path("folder"));
  EXPECT_THAT(fx::inputErrorOf([&] { exportSubmission(dir, path("folder")); }),
              HasSubstr("is not an R2R submission"));
  EXPECT_EQ(exportSubmission(dir, path("sub.json")), 1);
  EXPECT_EQ(exportSubmission(dir, path("sub.json")), 1);  // its own output is replaced
  EXPECT_EQ(loadPredictions(path("sub.json")).size(), 1u);
  EXPECT_FALSE(fs::exists(path("sub.json.tmp")));
  EXPECT_THAT(fx::inputErrorOf([&] { exportSubmission(path("nothing"), path("x.json")); }),
              HasSubstr("episodes.jsonl: not found"));
}

}  // namespace
}  // namespace navbridge::bridge
