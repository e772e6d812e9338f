// End-to-end tests of `navbridge report` and `navbridge map`: the report of a bundled-world eval
// is well-formed static HTML whose every image exists and is a valid PNG; when chromium is
// installed, headless Chromium loads the page with every image.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>

#include "sim/core/json_input.h"
#include "tests/common/chromium.h"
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
const std::string kRobots = navbridge::testing::sourceDir() + "/configs/robots";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

// Checks that the HTML's elements nest: every non-void element is closed, in order.
void expectBalanced(const std::string& html) {
  static const std::set<std::string> kVoid = {"meta", "img", "br", "hr", "link", "input"};
  std::vector<std::string> open;
  const std::regex tag("<(/?)([a-zA-Z][a-zA-Z0-9]*)[^>]*>");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), tag); it != std::sregex_iterator();
       ++it) {
    const std::string name = (*it)[2];
    if (kVoid.count(name)) continue;
    if ((*it)[1].length() == 0) {
      open.push_back(name);
    } else {
      ASSERT_FALSE(open.empty()) << "</" << name << "> closes nothing";
      ASSERT_EQ(open.back(), name) << "</" << name << "> closes <" << open.back() << ">";
      open.pop_back();
    }
  }
  EXPECT_TRUE(open.empty()) << "unclosed <" << (open.empty() ? "" : open.back()) << ">";
}

// The src of every <img>, which must be a relative path to a valid PNG.
std::vector<std::string> expectImagesArePngs(const fs::path& report_dir, const std::string& html) {
  std::vector<std::string> srcs;
  const std::regex img("<img [^>]*src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator();
       ++it) {
    const std::string src = (*it)[1];
    srcs.push_back(src);
    EXPECT_FALSE(fs::path(src).is_absolute()) << src;
    EXPECT_EQ(src.find(':'), std::string::npos) << src;  // no scheme
    const fs::path file = report_dir / src;
    EXPECT_TRUE(fs::exists(file)) << src;
    if (!fs::exists(file)) continue;
    EXPECT_EQ(readFileText(file.string()).substr(0, 8), "\x89PNG\r\n\x1a\n") << src;
    const cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR);
    EXPECT_FALSE(m.empty()) << src;
    EXPECT_GT(m.cols, 100) << src;
  }
  return srcs;
}

// Loads a copy of the page (report/check.html) in headless Chromium at 1400 px wide and returns
// its DOM after load: the body has data-images "loaded" when every image decoded (else
// "missing") and data-scroll "none" when the page does not scroll horizontally.
std::string chromiumChecks(const std::string& browser, const fs::path& report,
                           const std::string& html) {
  std::string check = html;
  check.replace(check.rfind("</body>"), 7,
                "<script>window.addEventListener('load', () => { document.body.setAttribute("
                "'data-images', [...document.images].every(i => i.complete && i.naturalWidth > "
                "0) ? 'loaded' : 'missing'); document.body.setAttribute('data-scroll', "
                "document.documentElement.scrollWidth > document.documentElement.clientWidth ? "
                "'horizontal ' + document.documentElement.scrollWidth + ' > ' + "
                "document.documentElement.clientWidth : 'none'); });</script></body>");
  std::ofstream(report / "check.html") << check;
  const auto dom =
      runCommand(browser +
                 " --headless --no-sandbox --disable-gpu --allow-file-access-from-files "
                 "--window-size=1400,2400 --virtual-time-budget=10000 --dump-dom " +
                 shellQuote("file://" + (report / "check.html").string()) + " 2>/dev/null");
  EXPECT_EQ(dom.status, 0) << dom.output;
  return dom.output;
}

// In headless Chromium at 1400 px: every image decodes and the page has no horizontal scroll.
// Skips the test, saying so, without Chromium (the page was then checked structurally only).
void expectLoadsInChromium(const fs::path& report, const std::string& html) {
  const std::string browser = navbridge::testing::chromiumBrowser();
  if (browser.empty()) {
    GTEST_SKIP() << "chromium is not installed (scripts/test installs it): the page was checked "
                    "structurally only";
  }
  const std::string dom = chromiumChecks(browser, report, html);
  EXPECT_THAT(dom, HasSubstr("data-images=\"loaded\""));
  EXPECT_THAT(dom, HasSubstr("data-scroll=\"none\""));
}

class ReportCli : public navbridge::testing::TempDirTest {
 protected:
  // A physics eval of the fetch body on house0002: the first 15 episodes include path 200024,
  // whose episodes have contacts, and several failures.
  void runEval() {
    const auto r =
        runCommand(nb() + " eval --quiet --world " + shellQuote(kWorlds + "/house0002") +
                   " --episode-set val_seen_r2r --max-episodes 15 --mode physics" + " --robot " +
                   shellQuote(kRobots + "/fetch.yaml") + " --out " + shellQuote(path("run")));
    ASSERT_EQ(r.status, 0) << r.output;
  }
};

std::size_t countOf(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1))
    ++n;
  return n;
}

TEST_F(ReportCli, EvalReportIsStaticWellFormedHtmlWithEveryImageAValidPng) {
  runEval();
  const Json summary = parseJson(readFileText(path("run/summary.json")), "summary.json");
  ASSERT_TRUE(summary.contains("worlds"));
  EXPECT_EQ(fs::path(summary["worlds"][0].get<std::string>()),
            fs::absolute(kWorlds + "/house0002").lexically_normal());
  EXPECT_TRUE(fs::exists(summary["robot_file"].get<std::string>()));

  const auto r = runCommand(nb() + " report --quiet " + shellQuote(path("run")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("report/index.html"));
  const fs::path report = path("run/report");
  const std::string html = readFileText((report / "index.html").string());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  expectBalanced(html);
  // Static: no scripts, nothing fetched from the network.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  // The summary table discrete vs continuous, the failure breakdown, the worst episodes.
  EXPECT_THAT(html, HasSubstr("<th>discrete</th><th>continuous</th>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l\">success</td>"));
  EXPECT_THAT(html, HasSubstr("action outcome"));
  EXPECT_THAT(html, HasSubstr("first failure"));
  EXPECT_THAT(html, HasSubstr("Worst "));
  // One map per worst episode shown: the run's failures, never its successes.
  const auto srcs = expectImagesArePngs(report, html);
  EXPECT_GE(srcs.size(), 1u);
  EXPECT_EQ(srcs.size(), countOf(html, "<div class=\"episode\">"));
}

TEST_F(ReportCli, OpensInHeadlessChromiumWithEveryImageLoaded) {
  const std::string browser = navbridge::testing::chromiumBrowser();
  if (browser.empty()) {
    GTEST_SKIP() << "chromium is not installed (scripts/test installs it); the HTML and images "
                    "are checked structurally by "
                    "EvalReportIsStaticWellFormedHtmlWithEveryImageAValidPng";
  }
  runEval();
  const auto r = runCommand(nb() + " report --quiet " + shellQuote(path("run")));
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path report = path("run/report");
  const std::string html = readFileText((report / "index.html").string());
  const std::string dom = chromiumChecks(browser, report, html);
  EXPECT_THAT(dom, HasSubstr("data-images=\"loaded\""));
  EXPECT_THAT(dom, HasSubstr("data-scroll=\"none\""));
  const std::string flags = " --headless --no-sandbox --disable-gpu ";
  const std::string shot = path("shot.png");
  const auto s =
      runCommand(browser + flags + "--window-size=1400,3000 --screenshot=" + shellQuote(shot) +
                 " " + shellQuote("file://" + (report / "index.html").string()) + " 2>&1");
  ASSERT_EQ(s.status, 0) << s.output;
  EXPECT_FALSE(cv::imread(shot).empty());
}

TEST_F(ReportCli, MapOfAnEpisodeAndOfAWorld) {
  runEval();
  const auto r = runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0002") +
                            " --run " + shellQuote(path("run")) + " --episode 200024_0 --out " +
                            shellQuote(path("ep.png")));
  ASSERT_EQ(r.status, 0) << r.output;
  const cv::Mat ep = cv::imread(path("ep.png"));
  EXPECT_FALSE(ep.empty());
  // The house is not large: the default is the whole scene, and --crop makes it smaller.
  const std::string episode = nb() + " map --world " + shellQuote(kWorlds + "/house0002") +
                              " --run " + shellQuote(path("run")) + " --episode 200024_0";
  const auto full = runCommand(episode + " --no-crop --out " + shellQuote(path("full.png")));
  ASSERT_EQ(full.status, 0) << full.output;
  const auto crop = runCommand(episode + " --crop --out " + shellQuote(path("crop.png")));
  ASSERT_EQ(crop.status, 0) << crop.output;
  EXPECT_EQ(cv::imread(path("full.png")).size(), ep.size());
  EXPECT_LT(cv::imread(path("crop.png")).cols, ep.cols);
  const auto both = runCommand(episode + " --crop --no-crop --out " + shellQuote(path("x.png")));
  EXPECT_NE(both.status, 0);
  const auto no_episode = runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0002") +
                                     " --crop --out " + shellQuote(path("x.png")));
  EXPECT_EQ(no_episode.status, 2) << no_episode.output;
  EXPECT_THAT(no_episode.output, HasSubstr("--crop: crops to an episode"));
  const auto w = runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0001") +
                            " --floor 0 --out " + shellQuote(path("world.png")));
  ASSERT_EQ(w.status, 0) << w.output;
  EXPECT_FALSE(cv::imread(path("world.png")).empty());

  // Bad input: an episode of another world, an unknown episode, a storey the world lacks.
  const auto other = runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0001") +
                                " --run " + shellQuote(path("run")) + " --episode 200024_0 --out " +
                                shellQuote(path("x.png")));
  EXPECT_EQ(other.status, 2) << other.output;
  EXPECT_THAT(other.output, HasSubstr("ran in house0002"));
  const auto unknown =
      runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0002") + " --run " +
                 shellQuote(path("run")) + " --episode nope_0 --out " + shellQuote(path("x.png")));
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_THAT(unknown.output, HasSubstr("nope_0"));
  const auto floor = runCommand(nb() + " map --world " + shellQuote(kWorlds + "/house0001") +
                                " --floor 4 --out " + shellQuote(path("x.png")));
  EXPECT_EQ(floor.status, 2) << floor.output;
  EXPECT_THAT(floor.output, HasSubstr("--floor"));
}

TEST_F(ReportCli, ValidateReportAnswersWhatIsBlockedFirstAndDrawsMapsOnlyWhereAnEdgeIsNotFree) {
  // Two worlds with same-named episode files, two bodies: vlnce passes nearly everywhere, fetch
  // (0.3 m radius) does not.
  std::string worlds;
  std::string episodes;
  for (const char* w : {"house0001", "house0002"}) {
    worlds += " --world " + shellQuote(kWorlds + "/" + w);
    episodes += " " + shellQuote(kWorlds + "/" + w + "/episodes/val_seen_r2r.json");
  }
  const auto v = runCommand(nb() + " validate --quiet" + worlds + " --robot " +
                            shellQuote(kRobots + "/vlnce.yaml") + " --robot " +
                            shellQuote(kRobots + "/fetch.yaml") + " --episodes" + episodes +
                            " --out " + shellQuote(path("val")));
  ASSERT_EQ(v.status, 0) << v.output;
  const auto r = runCommand(nb() + " report --quiet " + shellQuote(path("val")));
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path report = path("val/report");
  const std::string html = readFileText((report / "index.html").string());
  expectBalanced(html);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // The summary and the first failing episodes come before the share table and the maps.
  const auto summary = html.find("<h3>Summary</h3>");
  ASSERT_NE(summary, std::string::npos);
  EXPECT_LT(summary, html.find("Edge verdicts"));
  EXPECT_LT(html.find("episode paths are not executable"), html.find("Edge verdicts"));
  EXPECT_THAT(html, HasSubstr("<h3 id=\"non-free-edges\">Edges that are not free</h3>"));
  EXPECT_THAT(html, HasSubstr("<h3 id=\"blocked-episodes\">Episodes that are not executable</h3>"));
  // The same file name in two worlds: two rows of the split, and their total.
  EXPECT_THAT(html, HasSubstr("<tr><td class=\"l\">val_seen_r2r</td><td class=\"l\">house0001"));
  EXPECT_THAT(html, HasSubstr("<tr><td class=\"l\">val_seen_r2r</td><td class=\"l\">house0002"));
  EXPECT_THAT(html, HasSubstr("all 2 scans"));
  // A map for each scan and robot with an edge that is not free, and no other.
  std::set<std::string> not_free;
  std::set<std::string> pairs;
  for (const Json& e : parseJsonLines(readFileText(path("val/edges.jsonl")), "edges.jsonl")) {
    const std::string png =
        "images/" + e["scan"].get<std::string>() + "_" + e["robot"].get<std::string>() + ".png";
    pairs.insert(png);
    if (e["verdict"] != "free") not_free.insert(png);
  }
  ASSERT_FALSE(not_free.empty());
  const auto srcs = expectImagesArePngs(report, html);
  EXPECT_EQ(std::set<std::string>(srcs.begin(), srcs.end()), not_free);
  ASSERT_LT(not_free.size(), pairs.size());  // vlnce is free on house0001
  EXPECT_THAT(html, HasSubstr("All edges free, no map drawn"));

  expectLoadsInChromium(report, html);
}

TEST_F(ReportCli, RobustnessReportHasSettingsTablesAndSvgPlotsThatLoadWithoutScrolling) {
  // A small sweep: its report is written by `robustness` and again by `report`.
  auto r = runCommand(nb() + " robustness --quiet --world " + shellQuote(kWorlds + "/house0001") +
                      " --episode-set val_seen_r2r --max-episodes 3 --agent oracle --mode "
                      "physics --robot " +
                      shellQuote(kRobots + "/vlnce.yaml") +
                      " --sweep localisation=2 --seeds 1 --out " + shellQuote(path("rob")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(path("rob/report/index.html")));
  r = runCommand(nb() + " report --quiet " + shellQuote(path("rob")));
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path report = path("rob/report");
  const std::string html = readFileText((report / "index.html").string());
  expectBalanced(html);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_THAT(html, HasSubstr("<h3>Settings</h3>"));
  EXPECT_THAT(html, HasSubstr("<h3>physics/vlnce</h3>"));
  std::vector<std::string> srcs;
  const std::regex img("<img [^>]*src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator();
       ++it) {
    const std::string src = (*it)[1];
    srcs.push_back(src);
    EXPECT_FALSE(fs::path(src).is_absolute()) << src;
    EXPECT_EQ(readFileText((report / src).string()).rfind("<?xml", 0), 0u) << src;
  }
  EXPECT_EQ(srcs.size(), 5u);  // success, SPL, nDTW, collisions, navigation error

  expectLoadsInChromium(report, html);
}

TEST_F(ReportCli, WorldsComeFromTheOptionWhenTheSummaryNamesNone) {
  runEval();
  Json summary = parseJson(readFileText(path("run/summary.json")), "summary.json");
  summary.erase("worlds");
  summary.erase("robot_file");
  std::ofstream(path("run/summary.json")) << summary.dump(2);
  const auto bare = runCommand(nb() + " report --quiet --worst 2 " + shellQuote(path("run")));
  ASSERT_EQ(bare.status, 0) << bare.output;
  std::string html = readFileText(path("run/report/index.html"));
  EXPECT_THAT(html, HasSubstr("No map: the world of scan house0002 is not known"));
  EXPECT_TRUE(expectImagesArePngs(path("run/report"), html).empty());

  const auto given = runCommand(nb() + " report --quiet --worst 2 --world " +
                                shellQuote(kWorlds + "/house0002") + " " + shellQuote(path("run")));
  ASSERT_EQ(given.status, 0) << given.output;
  html = readFileText(path("run/report/index.html"));
  EXPECT_EQ(html.find("No map"), std::string::npos);
  EXPECT_EQ(expectImagesArePngs(path("run/report"), html).size(),
            countOf(html, "<div class=\"episode\">"));
  EXPECT_GE(countOf(html, "<div class=\"episode\">"), 1u);
}

TEST_F(ReportCli, AFolderThatIsNoRunIsAnInputError) {
  fs::create_directories(path("empty"));
  const auto r = runCommand(nb() + " report " + shellQuote(path("empty")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("not a run folder"));
}

TEST_F(ReportCli, RemovesOnlyTheImagesItWroteAndNeverFollowsALink) {
  const std::string demo = navbridge::testing::sourceDir() + "/worlds/demo_scoring";
  auto r = runCommand(nb() + " eval --quiet --mode teleport --connectivity " +
                      shellQuote(demo + "/connectivity") + " --episodes " +
                      shellQuote(demo + "/episodes.json") + " --max-episodes 3 --out " +
                      shellQuote(path("run")));
  ASSERT_EQ(r.status, 0) << r.output;
  // report/images a link to someone's pictures: refused, and they stay.
  fs::create_directories(path("pictures"));
  std::ofstream(path("pictures/holiday.png")) << "mine";
  fs::create_directories(path("run/report"));
  fs::create_symlink(path("pictures"), path("run/report/images"));
  r = runCommand(nb() + " report --quiet " + shellQuote(path("run")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("run/report/images") + ": is a symbolic link"));
  EXPECT_EQ(readFileText(path("pictures/holiday.png")), "mine");
  // In a real images folder, an earlier report's pictures go, anything else stays.
  fs::remove(path("run/report/images"));
  fs::create_directories(path("run/report/images/notes"));
  std::ofstream(path("run/report/images/old.png")) << "an earlier report's map";
  std::ofstream(path("run/report/images/notes.txt")) << "mine";
  r = runCommand(nb() + " report --quiet " + shellQuote(path("run")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(path("run/report/images/old.png")));
  EXPECT_EQ(readFileText(path("run/report/images/notes.txt")), "mine");
  EXPECT_TRUE(fs::is_directory(path("run/report/images/notes")));
  fs::create_symlink(path("pictures/holiday.png"), path("run/report/images/map.png"));
  r = runCommand(nb() + " report --quiet " + shellQuote(path("run")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("map.png: is a symbolic link"));
  EXPECT_EQ(readFileText(path("pictures/holiday.png")), "mine");
}

// An oracle eval of the first `episodes` validation episodes of `world` (house0002's first 15:
// 5 paths of 3 instructions) in `mode`, with the robot file `robot`; `extra` adds options.
std::string oracleRun(const std::string& out, const std::string& mode,
                      const std::string& extra = "", const std::string& robot = "fetch.yaml",
                      const std::string& world = "house0002", int episodes = 15) {
  const auto r = runCommand(
      nb() + " eval --quiet --agent oracle --world " + shellQuote(kWorlds + "/" + world) +
      " --episode-set val_seen_r2r --max-episodes " + std::to_string(episodes) + " --mode " + mode +
      " --robot " + shellQuote(kRobots + "/" + robot) + " " + extra + " --out " + shellQuote(out));
  EXPECT_EQ(r.status, 0) << r.output;
  return out;
}

// The row of the comparison table named `name`, from its <tr> to its </tr>.
std::string comparisonRow(const std::string& html, const std::string& name) {
  const std::size_t table = html.find("<table class=\"compare\">");
  const std::size_t at = html.find("<tr><td class=\"l\">" + name + "</td>", table);
  if (table == std::string::npos || at == std::string::npos) return "";
  return html.substr(at, html.find("</tr>", at) - at);
}

// A difference as the comparison writes it: signed, 4 decimals, 0 without a sign.
std::string signedCell(double v) {
  const std::string t = fmt::format("{:+.4f}", v);
  return t == "+0.0000" || t == "-0.0000" ? "0.0000" : t;
}

TEST_F(ReportCli, FlashAgainstPhysicsIsOneTableOfBothSummariesAndTheirDifference) {
  const std::string a = oracleRun(path("flash"), "teleport");
  const std::string b = oracleRun(path("physics"), "physics");
  const Json sa = parseJson(readFileText(a + "/summary.json"), "a");
  const Json sb = parseJson(readFileText(b + "/summary.json"), "b");
  // The runs differ: the fetch body misses the goal of one path and touches a bed on another
  // when driven, never when teleported.
  ASSERT_GT(sa["continuous"]["success"].get<double>(), sb["continuous"]["success"].get<double>());
  ASSERT_LT(sa["episode_rates"]["collision_rate"].get<double>(),
            sb["episode_rates"]["collision_rate"].get<double>());

  const auto r =
      runCommand(nb() + " report --quiet " + shellQuote(a) + " --compare " + shellQuote(b));
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path report = fs::path(a) / "report";
  const std::string html = readFileText((report / "index.html").string());
  expectBalanced(html);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_THAT(html,
              HasSubstr("<h2 id=\"comparison\">Comparison: teleport (flash) vs physics</h2>"));
  EXPECT_THAT(html, HasSubstr("<th>A: teleport (flash)</th><th>B: physics</th><th>B − A</th>"
                              "<th>95 % interval of B − A</th>"));
  const Json j = parseJson(readFileText((report / "comparison.json").string()), "comparison");
  // The interval is over paths: the records' path ids (instr_id <path_id>_<k>).
  std::set<std::string> paths;
  for (const Json& e : parseJsonLines(readFileText(a + "/episodes.jsonl"), "a"))
    paths.insert(
        e["instr_id"].get<std::string>().substr(0, e["instr_id"].get<std::string>().rfind('_')));
  EXPECT_EQ(j["paths"], paths.size());
  EXPECT_EQ(j["episodes"], 15);
  EXPECT_EQ(j["run_a"]["mode"], "teleport");
  EXPECT_EQ(j["run_b"]["mode"], "physics");
  EXPECT_EQ(j["differing_settings"], Json::array({"mode"}));
  const std::vector<std::array<std::string, 3>> rows = {
      {"SR", "continuous", "success"},
      {"SPL", "continuous", "spl"},
      {"NE (m)", "continuous", "navigation_error"},
      {"TL (m)", "continuous", "trajectory_length"},
      {"nDTW", "continuous", "ndtw"},
      {"SDTW", "continuous", "sdtw"},
      {"OSR", "continuous", "oracle_success"},
      {"fall rate", "episode_rates", "fall_rate"},
      {"stuck rate", "episode_rates", "stuck_rate"},
      {"collision rate", "episode_rates", "collision_rate"},
      {"collisions / episode", "continuous", "collisions"}};
  ASSERT_EQ(j["metrics"].size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& [name, family, key] = rows[k];
    const double va = sa[family][key].get<double>();
    const double vb = sb[family][key].get<double>();
    const Json& m = j["metrics"][k];
    EXPECT_EQ(m["name"], name);
    EXPECT_EQ(m["a"].get<double>(), va) << name;
    EXPECT_EQ(m["b"].get<double>(), vb) << name;
    EXPECT_EQ(m["difference"].get<double>(), vb - va) << name;
    EXPECT_LE(m["lo"].get<double>(), vb - va) << name;
    EXPECT_GE(m["hi"].get<double>(), vb - va) << name;
    const std::string row = comparisonRow(html, name);
    EXPECT_THAT(row, HasSubstr(fmt::format("<td>{:.4f}</td><td>{:.4f}</td>", va, vb))) << name;
    EXPECT_THAT(row, HasSubstr(signedCell(vb - va) + "<")) << name;
    EXPECT_THAT(row, HasSubstr("[" + signedCell(m["lo"].get<double>()) + ", " +
                               signedCell(m["hi"].get<double>()) + "]"))
        << name;
  }
  // B's own report has its rates beside SR and SPL, with the rules it counted them by.
  ASSERT_EQ(runCommand(nb() + " report --quiet " + shellQuote(b)).status, 0);
  const std::string own = readFileText(b + "/report/index.html");
  EXPECT_THAT(own,
              HasSubstr(fmt::format("<td class=\"l\">collision rate</td><td>-</td><td>{:.4f}</td>",
                                    sb["episode_rates"]["collision_rate"].get<double>())));
  EXPECT_THAT(own, HasSubstr("over some window of 10 consecutive actions"));
  EXPECT_FALSE(fs::exists(b + "/report/comparison.json"));
  expectLoadsInChromium(report, html);
}

TEST_F(ReportCli, RunsThatCannotBeComparedAreRefusedNamingWhatDiffers) {
  const std::string a = oracleRun(path("flash"), "teleport");
  const auto compare = [&](const std::string& b) {
    const auto r =
        runCommand(nb() + " report --quiet " + shellQuote(a) + " --compare " + shellQuote(b));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_FALSE(fs::exists(a + "/report/index.html")) << "nothing is written for a refusal";
    return r.output;
  };
  // Other episodes: the first 12 of the 15.
  EXPECT_THAT(compare(oracleRun(path("fewer"), "physics", "", "fetch.yaml", "house0002", 12)),
              HasSubstr("/fewer/episodes.jsonl: instr_id 200024_0: missing here, but in " + a +
                        "/episodes.jsonl (15 episodes there, 12 here)"));
  // Another body, seed, world.
  EXPECT_THAT(compare(oracleRun(path("locobot"), "physics", "", "locobot.yaml")),
              HasSubstr("/locobot/summary.json: robot: \"locobot\" here, \"fetch\" in " + a));
  EXPECT_THAT(compare(oracleRun(path("seed"), "physics", "--seed 2")),
              HasSubstr("/seed/summary.json: seed: 2 here, 1 in " + a +
                        "/summary.json: only the mode (and the controller file) may differ"));
  EXPECT_THAT(compare(oracleRun(path("world"), "physics", "", "fetch.yaml", "house0001")),
              HasSubstr("/world/summary.json: worlds:"));
  // An unfinished run: a resume that has not written its summary yet.
  const std::string b = oracleRun(path("physics"), "physics");
  std::string lines = readFileText(b + "/episodes.jsonl");
  lines.resize(lines.rfind('\n', lines.size() - 2) + 1);
  std::ofstream(b + "/episodes.jsonl", std::ios::trunc) << lines;
  EXPECT_THAT(compare(b), HasSubstr("/physics/summary.json: episodes: 15, but " + b +
                                    "/episodes.jsonl holds 14 records: the run is unfinished"));
  fs::remove(b + "/summary.json");
  EXPECT_THAT(compare(b), HasSubstr("/physics/summary.json: missing: the run has not finished"));
}

}  // namespace
}  // namespace navbridge
