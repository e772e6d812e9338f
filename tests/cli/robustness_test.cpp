// End-to-end tests of `navbridge robustness`: level 0 is `navbridge eval`, the oracle degrades
// with noise, the same seeds give the same table, and the plots are written.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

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

const std::string kWorlds = navbridge::testing::sourceDir() + "/worlds";
const std::string kVlnce = navbridge::testing::sourceDir() + "/configs/robots/vlnce.yaml";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

std::string inputs() {
  return " --quiet --world " + shellQuote(kWorlds + "/house0001") + " --world " +
         shellQuote(kWorlds + "/house0003") +
         " --episode-set val_seen_r2r --agent oracle --robot " + shellQuote(kVlnce);
}

class RobustnessCli : public navbridge::testing::TempDirTest {};

TEST_F(RobustnessCli, LevelZeroIsEvalAndTheOracleDegradesWithNoise) {
  auto r = runCommand(nb() + " robustness" + inputs() +
                      " --mode kinematic --sweep actuation=2,4 --sweep localisation=2,4 --seeds 2"
                      " --out " +
                      shellQuote(path("rob")));
  ASSERT_EQ(r.status, 0) << r.output;
  // Level 0, seed 1, is `navbridge eval --seed 1` on the same inputs, byte for byte.
  r = runCommand(nb() + " eval" + inputs() + " --mode kinematic --seed 1 --out " +
                 shellQuote(path("eval")));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string level0 = path("rob/runs/kinematic-vlnce/none-0/seed-1");
  EXPECT_EQ(readFileText(level0 + "/episodes.jsonl"), readFileText(path("eval/episodes.jsonl")));
  EXPECT_EQ(readFileText(level0 + "/summary.json"), readFileText(path("eval/summary.json")));

  // SR and nDTW fall as the noise grows: each level's mean is within the previous level's
  // interval or below it, and the largest noise is clearly worse than none.
  const Json table = parseJson(readFileText(path("rob/robustness.json")), "robustness.json");
  std::map<std::string, std::map<double, Json>> by_model;
  Json none;
  for (const auto& row : table.at("rows")) {
    if (row.at("model") == "none") none = row.at("metrics");
    by_model[row.at("model").get<std::string>()][row.at("level").get<double>()] = row.at("metrics");
  }
  ASSERT_FALSE(none.is_null());
  for (const char* model : {"actuation", "localisation"}) {
    for (const char* metric : {"success", "ndtw"}) {
      SCOPED_TRACE(std::string(model) + " " + metric);
      Json prev = none;
      for (const auto& [level, m] : by_model.at(model)) {
        EXPECT_LE(m[metric]["mean"].get<double>(), prev[metric]["ci95"][1].get<double>() + 1e-12)
            << "level " << level;
        prev = m;
      }
    }
    EXPECT_LT(by_model.at(model).at(4.0)["ndtw"]["mean"].get<double>(),
              none["ndtw"]["ci95"][0].get<double>())
        << model;
  }
  EXPECT_LT(by_model.at("localisation").at(4.0)["success"]["mean"].get<double>(),
            none["success"]["mean"].get<double>());
  for (const char* plot : {"actuation_success", "actuation_ndtw", "localisation_spl",
                           "localisation_navigation_error"}) {
    const std::string svg = path("rob/plots/") + plot + ".svg";
    ASSERT_TRUE(fs::exists(svg)) << svg;
    EXPECT_THAT(readFileText(svg), HasSubstr("<svg xmlns=\"http://www.w3.org/2000/svg\""));
  }
  // Kinematic collisions are 0 by construction: no plot.
  EXPECT_FALSE(fs::exists(path("rob/plots/localisation_collisions.svg")));
  const std::string csv = readFileText(path("rob/robustness.csv"));
  EXPECT_EQ(csv.rfind("curve,model,level,seeds,episodes,success,success_lo,success_hi,", 0), 0u);
  // The noise-free row first.
  EXPECT_LT(csv.find("\nkinematic/vlnce,none,0,2,72,"), csv.find("\nkinematic/vlnce,actuation,"));
  EXPECT_THAT(csv, HasSubstr("kinematic/vlnce,localisation,4,2,72,"));
  // The report: settings with the command as given, the run folders linked.
  const std::string html = readFileText(path("rob/report/index.html"));
  EXPECT_THAT(html, HasSubstr("<h3>Settings</h3>"));
  EXPECT_THAT(html, HasSubstr("--sweep actuation=2,4 --sweep localisation=2,4 --seeds 2"));
  EXPECT_THAT(html, HasSubstr("href=\"../runs/kinematic-vlnce/localisation-4/seed-2/\""));
  EXPECT_THAT(html, HasSubstr("src=\"images/robustness_localisation_success.svg\""));
}

TEST_F(RobustnessCli, SameSeedsSameTablesAndResumeKeepsFinishedRuns) {
  const std::string cmd = nb() + " robustness" + inputs() +
                          " --mode physics --sweep drift=2 --sweep start=1 --seeds 2 --out ";
  auto r = runCommand(cmd + shellQuote(path("a")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(cmd + shellQuote(path("b")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readFileText(path("a/robustness.csv")), readFileText(path("b/robustness.csv")));
  // The JSON's rows are equal; its settings differ only in the command's --out.
  const auto rowsOf = [&](const char* out) {
    return parseJson(readFileText(path(out) + "/robustness.json"), "robustness.json").at("rows");
  };
  EXPECT_EQ(rowsOf("a"), rowsOf("b"));
  // The table differs from the noise-free level where noise was on.
  EXPECT_THAT(readFileText(path("a/robustness.csv")), HasSubstr("physics/vlnce,drift,2,2,72,"));
  // Without --resume an existing run folder is an error; with it, nothing is rerun.
  r = runCommand(cmd + shellQuote(path("a")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("exists already: use --resume"));
  fs::remove_all(path("a/runs/physics-vlnce/drift-2/seed-2"));
  r = runCommand(cmd + shellQuote(path("a")) + " --resume");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readFileText(path("a/robustness.csv")), readFileText(path("b/robustness.csv")));
}

TEST_F(RobustnessCli, BadInputNamesTheOption) {
  auto r = runCommand(nb() + " robustness" + inputs() +
                      " --mode teleport --sweep actuation=1 --out " + shellQuote(path("x")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--mode: robustness needs a body"));
  r = runCommand(nb() + " robustness" + inputs() + " --mode kinematic --sweep wind=1 --out " +
                 shellQuote(path("x")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("unknown noise model 'wind'"));
  r = runCommand(nb() + " eval" + inputs() + " --mode teleport --noise " +
                 shellQuote(navbridge::testing::sourceDir() + "/configs/noise/locobot.yaml") +
                 " --out " + shellQuote(path("y")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--noise: teleport mode has no body"));
}

}  // namespace
}  // namespace navbridge
