// End-to-end tests of `navbridge export-submission`: an eval run's submission scores, with
// `navbridge score`, to the run's own discrete metrics; `validate --predictions` reads it; a
// file that is not a submission is never replaced.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

const std::string kWorld = navbridge::testing::sourceDir() + "/worlds/house0002";
const std::string kEpisodes = kWorld + "/episodes/val_seen_r2r.json";
const std::string kRobot = navbridge::testing::sourceDir() + "/configs/robots/fetch.yaml";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

class ExportSubmissionCli : public navbridge::testing::TempDirTest {
 protected:
  // The fetch body in kinematic mode over the whole file: some of its moves fail, so the
  // localised paths differ from the reference paths and the metrics are not all 1.
  void runEval() {
    const auto r =
        runCommand(nb() + " eval --quiet --world " + shellQuote(kWorld) + " --episodes " +
                   shellQuote(kEpisodes) + " --mode kinematic --robot " + shellQuote(kRobot) +
                   " --out " + shellQuote(path("run")));
    ASSERT_EQ(r.status, 0) << r.output;
  }
};

TEST_F(ExportSubmissionCli, ScoresToTheRunsDiscreteMetricsAndValidateReadsIt) {
  runEval();
  auto r = runCommand(nb() + " export-submission " + shellQuote(path("run")) + " --out " +
                      shellQuote(path("sub.json")));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto records = parseJsonLines(readFileText(path("run/episodes.jsonl")), "episodes.jsonl");
  EXPECT_THAT(r.output, HasSubstr(std::to_string(records.size()) + " trajectories"));
  const Json sub = parseJson(readFileText(path("sub.json")), "sub.json");
  ASSERT_EQ(sub.size(), records.size());
  for (std::size_t i = 0; i < sub.size(); ++i) {
    EXPECT_EQ(sub[i]["instr_id"], records[i]["instr_id"]);
    ASSERT_EQ(sub[i]["trajectory"].size(), records[i]["discrete_path"].size());
    for (std::size_t k = 0; k < sub[i]["trajectory"].size(); ++k) {
      EXPECT_EQ(sub[i]["trajectory"][k][0], records[i]["discrete_path"][k]);
      EXPECT_EQ(sub[i]["trajectory"][k][2], 0.0);
    }
  }

  // Scored on the world's graph as Matterport3D data: the run's discrete means.
  fs::create_directories(path("conn"));
  std::ofstream(path("conn/scans.txt")) << "house0002\n";
  fs::copy_file(kWorld + "/connectivity.json", path("conn/house0002_connectivity.json"));
  // Without --allow-missing: the submission has every episode of the file.
  r = runCommand(nb() + " score --connectivity " + shellQuote(path("conn")) + " --episodes " +
                 shellQuote(kEpisodes) + " --predictions " + shellQuote(path("sub.json")) +
                 " --summary " + shellQuote(path("score.json")));
  ASSERT_EQ(r.status, 0) << r.output;
  const Json summary = parseJson(readFileText(path("run/summary.json")), "summary.json");
  const Json score = parseJson(readFileText(path("score.json")), "score.json");
  EXPECT_EQ(score["overall"]["episodes"], summary["episodes"]);
  EXPECT_EQ(score["overall"]["missing"], 0);
  EXPECT_LT(summary["discrete"]["success"].get<double>(), 1.0);  // not a trivial run
  EXPECT_GT(summary["discrete"]["success"].get<double>(), 0.0);
  for (const char* m : {"success", "oracle_success", "spl", "spl_ref_length", "ndtw", "sdtw", "cls",
                        "navigation_error", "oracle_error", "trajectory_length", "steps"}) {
    EXPECT_NEAR(score["overall"]["mean"][m].get<double>(), summary["discrete"][m].get<double>(),
                1e-9)
        << m;
  }

  r = runCommand(nb() + " validate --quiet --world " + shellQuote(kWorld) + " --robot " +
                 shellQuote(kRobot) + " --predictions " + shellQuote(path("sub.json")) + " --out " +
                 shellQuote(path("val")));
  ASSERT_EQ(r.status, 0) << r.output;
  int predictions = 0;
  for (const Json& p : parseJsonLines(readFileText(path("val/episodes.jsonl")), "episodes")) {
    if (p["group"] == "predictions") ++predictions;
  }
  EXPECT_EQ(predictions, static_cast<int>(sub.size()));
}

TEST_F(ExportSubmissionCli, ReplacesOnlyASubmission) {
  runEval();
  const std::string out = " --out " + shellQuote(path("sub.json"));
  // A file of other data is never replaced: exit 2, naming it.
  std::ofstream(path("sub.json")) << "{\"my\": \"notes\"}";
  auto r = runCommand(nb() + " export-submission " + shellQuote(path("run")) + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("sub.json") + ": exists and is not an R2R submission"));
  EXPECT_EQ(readFileText(path("sub.json")), "{\"my\": \"notes\"}");
  // An earlier submission is.
  std::ofstream(path("sub.json"), std::ios::trunc)
      << R"([{"instr_id": "x_0", "trajectory": [["a", 0, 0]]}])";
  r = runCommand(nb() + " export-submission " + shellQuote(path("run")) + out);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(parseJson(readFileText(path("sub.json")), "sub.json").size(),
            parseJsonLines(readFileText(path("run/episodes.jsonl")), "episodes.jsonl").size());
  // A folder that is no eval run.
  fs::create_directories(path("empty"));
  r = runCommand(nb() + " export-submission " + shellQuote(path("empty")) + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("episodes.jsonl: not found"));
}

}  // namespace
}  // namespace navbridge
