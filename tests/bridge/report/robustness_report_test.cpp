#include "bridge/report/robustness_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "bridge/episode/record.h"
#include "bridge/report/report.h"
#include "bridge/run/robustness.h"
#include "sim/core/json_input.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

// A robustness folder of two curves (kinematic and physics), sweeps localisation (given
// first) and actuation, two seeds per level, with run folders under runs/.
class RobustnessReport : public navbridge::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    out_ = path("rob");
    RobustnessInfo info;
    info.agent = "oracle";
    info.worlds = {"worlds/house0001"};
    info.episode_sets = {"val_seen_r2r"};
    info.max_actions = 30;
    info.modes = {"kinematic", "physics"};
    info.robots = {"configs/robots/vlnce.yaml"};
    info.seeds = 2;
    info.command = "navbridge robustness --agent oracle --sweep localisation=1,2";
    const NoiseConfig base = locobotNoise();
    info.sweeps = {{"localisation", {0, 1, 2}, noiseScales(base, "localisation")},
                   {"actuation", {0, 2}, noiseScales(base, "actuation")}};
    std::vector<RobustnessRow> rows;
    for (const std::string mode : {"kinematic", "physics"}) {
      for (const auto& [model, level] : std::vector<std::pair<std::string, double>>{
               {"actuation", 2.0}, {"localisation", 2.0}, {"none", 0.0}, {"localisation", 1.0}}) {
        std::vector<std::string> dirs;
        for (int seed = 1; seed <= 2; ++seed) {
          const std::string rel = "runs/" + mode + "-vlnce/" + levelName(model, level) + "/seed-" +
                                  std::to_string(seed);
          dirs.push_back(seedRun(out_ + "/" + rel, 1.0 - 0.2 * level, seed));
        }
        RobustnessRow row = aggregateLevel(dirs, 200, 3);
        row.curve = mode + "/vlnce";
        row.model = model;
        row.level = level;
        for (int seed = 1; seed <= 2; ++seed)
          row.runs.push_back("runs/" + mode + "-vlnce/" + levelName(model, level) + "/seed-" +
                             std::to_string(seed));
        rows.push_back(row);
      }
    }
    sortRobustnessRows(rows, {"localisation", "actuation"});
    writeRobustnessTable(rows, out_, info);
  }

  // Ten episodes, a share `p` of them successful.
  static std::string seedRun(const std::string& dir, double p, int seed) {
    fs::create_directories(dir);
    std::ofstream f(dir + "/episodes.jsonl");
    for (int i = 0; i < 10; ++i) {
      EpisodeRecord r;
      r.instr_id = std::to_string(i) + "_0";
      r.scan = "house";
      r.agent = "oracle";
      r.continuous.success = r.discrete.success = (i + seed) % 10 < p * 10 ? 1.0 : 0.0;
      r.continuous.spl = 0.8 * r.continuous.success;
      r.continuous.ndtw = 0.9 * r.continuous.success;
      r.continuous.collisions = i % 3;
      f << recordToJson(r) << "\n";
    }
    return dir;
  }

  std::string out_;
};

TEST_F(RobustnessReport, SettingsFirstBaselineFirstFormattedCellsAndLinksThatResolve) {
  const std::string index = writeReport(out_, {});
  const std::string html = readFileText(index);
  // The answer first, then the settings table, then the curves' tables.
  const auto breaks = html.find("What noise breaks it");
  const auto settings = html.find("<h3>Settings</h3>");
  const auto curve = html.find("<h3>kinematic/vlnce</h3>");
  ASSERT_NE(breaks, std::string::npos);
  ASSERT_NE(settings, std::string::npos);
  ASSERT_NE(curve, std::string::npos);
  EXPECT_LT(breaks, settings);
  EXPECT_LT(settings, curve);
  for (const char* s : {">agent</th><td class=\"l\">oracle<", ">worlds</th>", "val_seen_r2r",
                        ">modes</th><td class=\"l\">kinematic, physics<", ">seeds</th>",
                        "built-in LoCoBot profile", "<code>navbridge robustness --agent oracle"}) {
    EXPECT_THAT(html, HasSubstr(s));
  }
  // The noise magnitudes per level.
  EXPECT_THAT(html, HasSubstr("σ x,y 0.4 m, σ yaw 10°"));
  EXPECT_THAT(html, HasSubstr("σ along/step 0.154 m, σ yaw/step 7.22°"));
  // In each curve's table the baseline row comes first, then localisation (the first sweep),
  // then actuation, each by level.
  for (const char* c : {"kinematic/vlnce", "physics/vlnce"}) {
    SCOPED_TRACE(c);
    const auto start = html.find(std::string("<h3>") + c + "</h3>");
    const auto end = html.find("</table>", start);
    const std::string table = html.substr(start, end - start);
    std::vector<std::string> models;
    const std::regex row("<tr[^>]*><td class=\"l\">([^<]*)</td><td>(×[0-9.]+)</td>");
    for (auto it = std::sregex_iterator(table.begin(), table.end(), row);
         it != std::sregex_iterator(); ++it)
      models.push_back((*it)[1].str() + " " + (*it)[2].str());
    EXPECT_THAT(models, ::testing::ElementsAre("none (baseline) ×0", "localisation ×1",
                                               "localisation ×2", "actuation ×2"));
    // Cells: three decimals, mean ± half the interval.
    EXPECT_TRUE(std::regex_search(table, std::regex(">[0-9]\\.[0-9]{3} ± [0-9]\\.[0-9]{3}<")));
    EXPECT_THAT(table, Not(HasSubstr("0.000000")));
    // Every seed links to its run folder, relative to report/.
    const std::regex link("href=\"([^\"]+)\"");
    int links = 0;
    for (auto it = std::sregex_iterator(table.begin(), table.end(), link);
         it != std::sregex_iterator(); ++it) {
      ++links;
      EXPECT_TRUE(fs::is_directory(fs::path(out_) / "report" / (*it)[1].str())) << (*it)[1];
    }
    EXPECT_EQ(links, 8);
  }
  // A run with an eval report is linked to it.
  fs::create_directories(out_ + "/runs/physics-vlnce/none-0/seed-1/report");
  std::ofstream(out_ + "/runs/physics-vlnce/none-0/seed-1/report/index.html") << "<html></html>";
  EXPECT_THAT(readFileText(writeReport(out_, {})),
              HasSubstr("href=\"../runs/physics-vlnce/none-0/seed-1/report/index.html\""));
}

TEST_F(RobustnessReport, PlotsInMetricOrderPerSweepWithoutKinematicCollisions) {
  const std::string html = readFileText(writeReport(out_, {}));
  std::vector<std::string> images;
  const std::regex img("<img src=\"images/robustness_([a-z_]+)\\.svg\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator();
       ++it)
    images.push_back((*it)[1]);
  EXPECT_THAT(images, ::testing::ElementsAre("localisation_success", "localisation_spl",
                                             "localisation_ndtw", "localisation_collisions",
                                             "localisation_navigation_error", "actuation_success",
                                             "actuation_spl", "actuation_ndtw",
                                             "actuation_collisions", "actuation_navigation_error"));
  for (const auto& name : images)
    EXPECT_TRUE(fs::exists(out_ + "/report/images/robustness_" + name + ".svg")) << name;
  // Collisions: the physics curve only, and the report says why.
  const std::string collisions =
      readFileText(out_ + "/report/images/robustness_localisation_collisions.svg");
  EXPECT_THAT(collisions, HasSubstr("physics/vlnce"));
  EXPECT_THAT(collisions, Not(HasSubstr("kinematic/vlnce")));
  EXPECT_THAT(html, HasSubstr("Not plotted: kinematic/vlnce"));
  // Success: continuous and discrete of both curves, the x axis in physical units.
  const std::string success =
      readFileText(out_ + "/report/images/robustness_localisation_success.svg");
  for (const char* s :
       {"kinematic/vlnce continuous", "kinematic/vlnce discrete", "physics/vlnce discrete",
        ">σ x,y</text>", ">0.4 m</text>", ">σ yaw</text>", "°</text>"})
    EXPECT_THAT(success, HasSubstr(s));
  // A report run again replaces its pictures.
  std::ofstream(out_ + "/report/images/stale.svg") << "<svg/>";
  writeReport(out_, {});
  EXPECT_FALSE(fs::exists(out_ + "/report/images/stale.svg"));
}

TEST_F(RobustnessReport, WhatNoiseBreaksItNamesTheFirstLevelBelowTheBaseline) {
  const std::string html = readFileText(writeReport(out_, {}));
  // Success 1.0 at level 0 (interval [1, 1]), 0.8 at ×1 with an interval reaching 1 (in 2.8 %
  // of resamples none of its three failing episodes is drawn), 0.6 at ×2.
  EXPECT_THAT(html, HasSubstr("<b>kinematic/vlnce</b>, localisation: success falls below the "
                              "noise-free interval at ×2 (σ x,y 0.4 m, σ yaw 10°): 0.600 vs "
                              "1.000 without noise."));
}

}  // namespace
}  // namespace navbridge::bridge
