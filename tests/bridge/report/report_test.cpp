// Static HTML reports of run folders (bridge/report/report.h): the kind of a folder, the eval
// and robustness sections, images that exist beside the page, escaping, and the errors.

#include "bridge/report/report.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "bridge/episode/record.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/robustness.h"
#include "bridge/world/world.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kWorld = fx::sourceDir() + "/worlds/house0001";

// The src of every <img> in `html`.
std::vector<std::string> imageSources(const std::string& html) {
  std::vector<std::string> out;
  const std::regex src("<img src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator();
       ++it) {
    out.push_back((*it)[1]);
  }
  return out;
}

bool isPng(const std::string& file) {
  return readFileText(file).substr(0, 8) == "\x89PNG\r\n\x1a\n";
}

class Report : public fx::TempDirTest {
 protected:
  // A teleport run of the oracle over the first episodes of the bundled world.
  std::string evalRun(const std::string& name) {
    WorldLoadOptions wo;
    wo.load_mesh = false;
    const auto episodes = loadEpisodes(loadWorld(kWorld, wo).episodesPath("val_seen_r2r"));
    const EvalWorlds worlds = EvalWorlds::fromWorldDirs({kWorld}, sim::BodySpec{}, false, false);
    EvalOptions o;
    o.bridge.mode = BridgeMode::kTeleport;
    o.agent = "random";
    o.max_episodes = 4;
    o.threads = 1;
    o.worlds = {kWorld};
    runEvaluation(worlds, episodes, o, path(name));
    return path(name);
  }
};

TEST(HtmlEscape, EscapesTheFiveSpecialCharacters) {
  EXPECT_EQ(htmlEscape(R"(<a href="x">Tom & Jerry's</a>)"),
            "&lt;a href=&quot;x&quot;&gt;Tom &amp; Jerry&#39;s&lt;/a&gt;");
  EXPECT_EQ(htmlEscape("plain text 1/2"), "plain text 1/2");
  EXPECT_EQ(htmlEscape(""), "");
}

TEST_F(Report, TheKindOfAFolderComesFromItsFiles) {
  EXPECT_EQ(fx::inputErrorOf([&] { runKind(path("absent")); }), path("absent") + ": not a folder");
  EXPECT_THAT(fx::inputErrorOf([&] { runKind(path("")); }), HasSubstr("not a run folder"));
  fs::create_directories(path("sweep"));
  std::ofstream(path("sweep/robustness.csv")) << "noise,success\n0,1\n";
  EXPECT_EQ(runKind(path("sweep")), "robustness");
  const std::string run = evalRun("run");
  EXPECT_EQ(runKind(run), "eval");
  fs::create_directories(run + "/plots");
  EXPECT_EQ(runKind(run), "eval+robustness");
  // episodes.jsonl without a summary naming the mode is not an eval run.
  fs::create_directories(path("half"));
  fs::copy_file(run + "/episodes.jsonl", path("half/episodes.jsonl"));
  EXPECT_THAT(fx::inputErrorOf([&] { runKind(path("half")); }), HasSubstr("not a run folder"));
}

TEST_F(Report, AnEvalReportHasItsTablesAndEveryImageBesideIt) {
  const std::string run = evalRun("run");
  // A picture of an earlier report does not linger.
  fs::create_directories(run + "/report/images");
  std::ofstream(run + "/report/images/stale.png") << "old";
  const std::string index = writeReport(run, {{}, {}, 2, 500, true, {}});
  EXPECT_EQ(index, run + "/report/index.html");
  const std::string html = readFileText(index);
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  EXPECT_THAT(html, HasSubstr("Run kind: eval."));
  EXPECT_THAT(html, HasSubstr("<h2>Evaluation</h2>"));
  EXPECT_THAT(html, HasSubstr("Metrics (means)"));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  for (const Json& r : parseJsonLines(readFileText(run + "/episodes.jsonl"), "episodes.jsonl")) {
    EXPECT_THAT(html, HasSubstr(r["instr_id"].get<std::string>()));
  }
  EXPECT_FALSE(fs::exists(run + "/report/images/stale.png"));
  const auto sources = imageSources(html);
  EXPECT_FALSE(sources.empty()) << "the worst episodes get maps of the recorded world";
  for (const std::string& src : sources) {
    EXPECT_EQ(src.rfind("images/", 0), 0u) << src;
    const std::string file = run + "/report/" + src;
    ASSERT_TRUE(fs::exists(file)) << src;
    EXPECT_TRUE(isPng(file)) << src;
  }
}

// The ids in the order they appear between `marker` and `end` in `html`.
std::vector<std::string> idsAfter(const std::string& html, const std::string& marker,
                                  const std::string& end, const std::vector<std::string>& ids) {
  std::vector<std::pair<std::size_t, std::string>> at;
  for (const auto& id : ids) {
    std::size_t pos = 0;
    while ((pos = html.find(marker + id + end, pos)) != std::string::npos) {
      at.emplace_back(pos, id);
      ++pos;
    }
  }
  std::sort(at.begin(), at.end());
  std::vector<std::string> out;
  for (const auto& [pos, id] : at) out.push_back(id);
  return out;
}

TEST_F(Report, WorstEpisodesAreDistinctFailuresNeverSuccessesAndIdsSortNaturally) {
  const std::string run = evalRun("run");
  std::vector<EpisodeRecord> records = readRecordFile(run + "/episodes.jsonl");
  ASSERT_EQ(records.size(), 4u);
  const std::vector<std::string> ids = {"10_0", "2_0", "2_1", "3_0"};
  const std::vector<std::string> causes = {"", "no-plan", "no-plan", "blocked"};
  const std::vector<double> ne = {0.5, 6.0, 8.0, 4.0};
  std::string lines;
  for (std::size_t i = 0; i < records.size(); ++i) {
    EpisodeRecord& r = records[i];
    r.instr_id = ids[i];
    r.first_failure = causes[i];
    r.end = EpisodeEnd::kStop;
    const double ok = i == 0 ? 1.0 : 0.0;
    r.discrete.success = r.continuous.success = ok;
    r.continuous.navigation_error = ne[i];
    r.discrete_path.push_back(r.discrete_path.front());  // no two alike
    for (std::size_t k = 0; k < i; ++k) r.discrete_path.push_back(r.discrete_path.front());
    lines += recordToJson(r) + "\n";
  }
  std::ofstream(run + "/episodes.jsonl", std::ios::trunc) << lines;
  const std::string html = readFileText(writeReport(run, {{}, {}, 2, 500, true, {}}));
  // Two shown: the worst no-plan (NE 8) and the blocked one, not the second no-plan, never the
  // success.
  EXPECT_EQ(idsAfter(html, "<div class=\"episode\"><h3>", " ", ids),
            (std::vector<std::string>{"2_1", "3_0"}));
  EXPECT_EQ(idsAfter(html, "<td class=\"l\">", "</td>", ids),
            (std::vector<std::string>{"2_0", "2_1", "3_0", "10_0"}));
}

TEST_F(Report, ARunOverSeveralScansHasAPerScanTable) {
  const std::string run = evalRun("run");
  const std::string html_one = readFileText(writeReport(run, {{}, {}, 2, 500, true, {}}));
  EXPECT_THAT(html_one, Not(HasSubstr("Per scan")));  // one scan: the means above say it all
  Json summary = parseJson(readFileText(run + "/summary.json"), "summary.json");
  ASSERT_TRUE(summary.contains("by_scan"));
  Json other = summary["by_scan"]["house0001"];
  other["errored"] = 1;
  summary["by_scan"]["<other>"] = other;
  std::ofstream(run + "/summary.json", std::ios::trunc) << summary.dump(2);
  const std::string html = readFileText(writeReport(run, {{}, {}, 2, 500, true, {}}));
  EXPECT_THAT(html, HasSubstr("<h3>Per scan</h3>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l\">house0001</td><td>4</td><td>0</td>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l\">&lt;other&gt;</td><td>4</td><td>1</td>"));
}

TEST_F(Report, ARunOverSeveralSplitsHasAPerSplitTable) {
  const std::string run = evalRun("run");
  // The records carry the set they came from, and the summary groups by it.
  for (const auto& r : readRecordFile(run + "/episodes.jsonl")) EXPECT_EQ(r.split, "val_seen_r2r");
  Json summary = parseJson(readFileText(run + "/summary.json"), "summary.json");
  ASSERT_TRUE(summary.contains("by_split"));
  ASSERT_EQ(summary["by_split"].size(), 1u);
  EXPECT_EQ(summary["by_split"]["val_seen_r2r"]["episodes"], 4);
  EXPECT_EQ(summary["by_split"]["val_seen_r2r"]["discrete"], summary["discrete"]);
  EXPECT_THAT(readFileText(writeReport(run, {{}, {}, 2, 500, true, {}})),
              Not(HasSubstr("Per split")));
  Json other = summary["by_split"]["val_seen_r2r"];
  other["episodes"] = 3;
  summary["by_split"]["train_r2r"] = other;
  std::ofstream(run + "/summary.json", std::ios::trunc) << summary.dump(2);
  const std::string html = readFileText(writeReport(run, {{}, {}, 2, 500, true, {}}));
  EXPECT_THAT(html, HasSubstr("<h3>Per split</h3>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l\">train_r2r</td><td>3</td><td>0</td>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l\">val_seen_r2r</td><td>4</td><td>0</td>"));
}

TEST_F(Report, ARobustnessReportEscapesNamesAndDrawsSvgPlots) {
  RobustnessRow row;
  row.curve = "physics/<odd> & robot";
  row.seeds = 1;
  row.episodes = 4;
  for (const auto& m : robustnessMetrics()) row.metrics[m] = {0.5, 0.25, 0.75};
  std::vector<RobustnessRow> rows = {row, row};
  rows[1].model = "drift";
  rows[1].level = 2.0;
  rows[0].model = "none";
  writeRobustnessTable(rows, path("sweep"));
  // Pictures of the older reports (PNG copies of plots/) do not come back.
  fs::create_directories(path("sweep/plots"));
  std::ofstream(path("sweep/plots/success.png"), std::ios::binary) << "\x89PNG\r\n\x1a\n";
  const std::string html = readFileText(writeReport(path("sweep"), {{}, {}, 6, 500, true, {}}));
  EXPECT_THAT(html, HasSubstr("<h2>Robustness</h2>"));
  EXPECT_THAT(html, HasSubstr("<h3>physics/&lt;odd&gt; &amp; robot</h3>"));
  EXPECT_THAT(html, HasSubstr(">0.500 ± 0.250</td>"));
  EXPECT_THAT(html, HasSubstr("title=\"95 % interval [0.250, 0.750]\""));
  const auto sources = imageSources(html);
  ASSERT_EQ(sources.size(), 5u);  // success, SPL, nDTW, collisions (physics), NE
  EXPECT_EQ(sources.front(), "images/robustness_drift_success.svg");
  for (const std::string& src : sources) {
    const std::string svg = readFileText(path("sweep/report/" + src));
    EXPECT_THAT(svg, HasSubstr("physics/&lt;odd&gt; &amp; robot")) << src;
  }
  // A robustness.json without settings (an older navbridge): the report says so.
  Json j = parseJson(readFileText(path("sweep/robustness.json")), "robustness.json");
  j.erase("settings");
  std::ofstream(path("sweep/robustness.json")) << j.dump();
  EXPECT_THAT(readFileText(writeReport(path("sweep"), {{}, {}, 6, 500, true, {}})),
              HasSubstr("not recorded"));
  // A folder with only a CSV (before robustness.json) says what is missing.
  fs::remove(path("sweep/robustness.json"));
  EXPECT_THAT(readFileText(writeReport(path("sweep"), {{}, {}, 6, 500, true, {}})),
              HasSubstr("no robustness.json"));
}

// A validate run folder by hand: robot r on scans a and b (every edge of b free), robot q on a.
std::string validateRun(const std::string& dir) {
  fs::create_directories(dir);
  std::ofstream(dir + "/summary.json") << R"({"robots": {"q": {"edges": {"total": 2}},
                                                         "r": {"edges": {"total": 4}}}})";
  const auto edge = [](const char* scan, const char* robot, const char* from, const char* to,
                       const char* verdict, const char* label, const char* ratio) {
    return fmt::format(
               R"({{"scan": "{}", "from": "{}", "to": "{}", "robot": "{}", "verdict": "{}", )"
               R"("straight_free": false, "min_clearance_m": 0.05, "plan_ratio": {}, )"
               R"("blocking_object": null, "blocking_label": {}}})",
               scan, from, to, robot, verdict, ratio, label) +
           "\n";
  };
  std::ofstream(dir + "/edges.jsonl")
      << edge("a", "r", "n1", "n2", "detour", "\"chair\"", "1.4")
      << edge("a", "r", "n2", "n3", "blocked", "\"door frame\"", "null")
      << edge("b", "r", "m1", "m2", "free", "null", "1.0")
      << edge("b", "r", "m2", "m3", "free", "null", "1.0")
      << edge("a", "q", "n1", "n2", "free", "null", "1.0")
      << edge("a", "q", "n2", "n3", "step", "\"step (stairs or a ledge)\"", "null");
  const auto path = [](const char* id, const char* scan, const char* robot, const char* split,
                       const char* failing, const char* reason) {
    const bool ok = failing == nullptr;
    return fmt::format(R"({{"instr_id": "{}", "scan": "{}", "robot": "{}", "group": "{}.json", )"
                       R"("split": "{}", "executable": {}, "first_failing_edge": {}, )"
                       R"("reason": {}}})",
                       id, scan, robot, split, split, ok ? "true" : "false",
                       ok ? "null" : fmt::format("\"{}\"", failing),
                       ok ? "null" : fmt::format("\"{}\"", reason)) +
           "\n";
  };
  // 10_0 fails on n3->n2, the reverse of the edge validated once as n2->n3, 11_0 on n2->n3.
  std::ofstream(dir + "/episodes.jsonl") << path("10_0", "a", "r", "train_r2r", "n3->n2", "blocked")
                                         << path("11_0", "a", "r", "train_r2r", "n2->n3", "blocked")
                                         << path("2_0", "a", "r", "train_r2r", nullptr, nullptr)
                                         << path("3_0", "b", "r", "train_r2r", nullptr, nullptr)
                                         << path("2_0", "a", "q", "train_r2r", "n2->n3", "step")
                                         << path("3_0", "b", "q", "train_r2r", nullptr, nullptr);
  return dir;
}

TEST_F(Report, AValidateReportListsWhatIsNotFreeAndWhereEpisodesFailOnTheFirstScreen) {
  const std::string run = validateRun(path("val"));
  const std::string html = readFileText(writeReport(run, {{}, {}, 6, 500, true, {}}));
  // The summary first: non-free edges per verdict and robot, then the failing episodes.
  const auto summary = html.find("<h3>Summary</h3>");
  const auto shares = html.find("Edge verdicts (share of edges)");
  ASSERT_NE(summary, std::string::npos);
  ASSERT_LT(summary, shares);
  EXPECT_THAT(html, HasSubstr("<tr><td class=\"l\">r</td><td>4</td><td><strong>1</strong></td>"
                              "<td>0</td><td>0</td><td>0</td><td>0</td><td><strong>1</strong>"
                              "</td><td>2/4 (0.500)</td></tr>"));
  const auto first = html.find("3 episode paths are not executable</strong>, on 2 distinct");
  ASSERT_NE(first, std::string::npos);
  EXPECT_LT(first, shares);
  // Non-free edges, the worst first: blocked (edge-1), step (edge-2), detour (edge-3).
  const auto blocked_row =
      html.find("<tr id=\"edge-1\"><td class=\"l\"><span id=\"verdict-blocked\">");
  const auto step_row = html.find("<tr id=\"edge-2\"><td class=\"l\"><span id=\"verdict-step\">");
  const auto detour_row =
      html.find("<tr id=\"edge-3\"><td class=\"l\"><span id=\"verdict-detour\">");
  ASSERT_NE(blocked_row, std::string::npos);
  EXPECT_LT(blocked_row, step_row);
  EXPECT_LT(step_row, detour_row);
  EXPECT_EQ(html.find("id=\"edge-4\""), std::string::npos);  // free edges are not listed
  EXPECT_THAT(html,
              HasSubstr("<td class=\"l\">door frame</td><td>-</td><td>0.0500</td><td>2</td>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l\">chair</td><td>1.4000</td>"));
  // Each failing episode links to its first failing edge, whichever way it was validated.
  EXPECT_THAT(
      html,
      HasSubstr(
          "<code>10_0</code> (a, train_r2r, r): <code><a href=\"#edge-1\">"
          "n3-&gt;n2</a></code> blocked by door frame &mdash; the first failure of 2 episode paths "
          "(r)</li>"));
  EXPECT_THAT(
      html,
      HasSubstr("<code>2_0</code> (a, train_r2r, q): <code><a href=\"#edge-2\">"
                "n2-&gt;n3</a></code> step (stairs or a ledge) &mdash; the first failure of 1 "
                "episode path (q)</li>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l id\"><a href=\"#edge-2\">n2-&gt;n3</a></td>"
                              "<td class=\"l\">step</td>"));
  EXPECT_LT(html.find("<code>10_0</code>"), html.find("<code>2_0</code> (a, train_r2r, q)"));
  // Per split: one row per split and scan, never the same-named files of two scans in one, then
  // their total.
  EXPECT_THAT(html, HasSubstr("<tr><td class=\"l\">train_r2r</td><td class=\"l\">a</td>"
                              "<td>0/1 (0.000)</td><td>1/3 (0.333)</td></tr>"));
  EXPECT_THAT(html, HasSubstr("<tr><td class=\"l\">train_r2r</td><td class=\"l\">b</td>"
                              "<td>1/1 (1.000)</td><td>1/1 (1.000)</td></tr>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"l\">all 2 scans</td><td>1/2 (0.500)</td>"
                              "<td>2/4 (0.500)</td></tr>"));
  // Per scan, and maps only where an edge is not free (no worlds here: validate's PNGs are
  // absent, so no picture), the others named.
  EXPECT_THAT(html, HasSubstr("<h3>Per scan</h3>"));
  EXPECT_THAT(html, HasSubstr("All edges free, no map drawn: b (r)."));
  EXPECT_THAT(html, HasSubstr("<h3 id=\"map-a_q\">a, q</h3>"));
  EXPECT_THAT(html, HasSubstr("<h3 id=\"map-a_r\">a, r</h3>"));
  EXPECT_THAT(html, Not(HasSubstr("<h3 id=\"map-b_r\">")));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
}

TEST_F(Report, AValidateReportCapsItsTablesAtMaxRowsAndSaysWhereTheRestIs) {
  const std::string run = validateRun(path("val"));
  const std::string html = readFileText(writeReport(run, {{}, {}, 6, 1, true, {}}));
  EXPECT_THAT(html, HasSubstr("The first 1 of 3 (--max-rows); all are in edges.jsonl."));
  EXPECT_THAT(html, HasSubstr("The first 1 of 3 (--max-rows); all are in episodes.jsonl."));
  EXPECT_EQ(html.find("id=\"edge-2\""), std::string::npos);
}

TEST_F(Report, TheRatesStandBesideSrAndSplWithTheirRulesAndOlderRunsSayNotRecorded) {
  const std::string run = evalRun("run");
  const std::string html = readFileText(writeReport(run, {{}, {}, 0, 500, true, {}}));
  const Json summary = parseJson(readFileText(run + "/summary.json"), "summary.json");
  for (const auto& [name, key] :
       {std::pair{"fall rate", "fall_rate"}, std::pair{"stuck rate", "stuck_rate"},
        std::pair{"collision rate", "collision_rate"}}) {
    const std::string row =
        fmt::format("<tr class=\"rate\"><td class=\"l\">{}</td><td>-</td><td>{:.4f}</td></tr>",
                    name, summary["episode_rates"][key].get<double>());
    EXPECT_THAT(html, HasSubstr(row));
    // In the headline table, after SPL and before nDTW.
    EXPECT_GT(html.find(row), html.find("<td class=\"l\">spl</td>"));
    EXPECT_LT(html.find(row), html.find("<td class=\"l\">ndtw</td>"));
  }
  // The rules from summary.json, and the errored episodes in the denominator.
  EXPECT_THAT(html, HasSubstr("shares of all 4 episodes"));
  EXPECT_THAT(html, HasSubstr("the denominator includes the errored episodes (0)"));
  EXPECT_THAT(html, HasSubstr("more than 0.5 m (fall_drop_m) below the floor"));
  EXPECT_THAT(html, HasSubstr("over some window of 10 consecutive actions the body&#39;s true "
                              "pose at its end was less than 0.2 m from and less than 15°"));

  // A run of an older navbridge: no episode_rates in its summary.json.
  Json old = summary;
  old.erase("episode_rates");
  std::ofstream(run + "/summary.json", std::ios::trunc) << old.dump(2);
  const std::string older = readFileText(writeReport(run, {{}, {}, 0, 500, true, {}}));
  for (const char* name : {"fall rate", "stuck rate", "collision rate"}) {
    EXPECT_THAT(older, HasSubstr(fmt::format(
                           "<td class=\"l\">{}</td><td>-</td><td>not recorded</td>", name)));
  }
  EXPECT_THAT(older, HasSubstr("rates: not recorded (this run&#39;s summary.json has no "
                               "episode_rates"));
}

TEST_F(Report, AComparisonIsWrittenBesideThePageAndAnEarlierOneDoesNotLinger) {
  const std::string a = evalRun("a");
  const std::string b = evalRun("b");
  ReportOptions options{{}, {}, 0, 500, true, {}};
  options.compare = b;
  const std::string html = readFileText(writeReport(a, options));
  EXPECT_THAT(html, HasSubstr("Comparison: teleport (flash) vs teleport (flash)"));
  EXPECT_THAT(html, HasSubstr("<h2>Evaluation of run A</h2>"));
  const Json j = parseJson(readFileText(a + "/report/comparison.json"), "comparison.json");
  EXPECT_EQ(j["episodes"], 4);
  EXPECT_EQ(j["differing_settings"], Json::array());
  // B from an older navbridge: its rates are not recorded, A's still are, and there is no
  // difference.
  Json old = parseJson(readFileText(b + "/summary.json"), "summary.json");
  old.erase("episode_rates");
  std::ofstream(b + "/summary.json", std::ios::trunc) << old.dump(2);
  EXPECT_THAT(readFileText(writeReport(a, options)),
              HasSubstr("<tr><td class=\"l\">fall rate</td><td>0.0000</td><td>not recorded</td>"
                        "<td>-</td><td>-</td></tr>"));
  // Without --compare the page is run A's alone, and the earlier comparison is gone.
  writeReport(a, {{}, {}, 0, 500, true, {}});
  EXPECT_FALSE(fs::exists(a + "/report/comparison.json"));
  // A folder that is not an eval run cannot be compared, and nothing is written.
  fs::create_directories(path("sweep"));
  std::ofstream(path("sweep/robustness.csv")) << "noise,success\n0,1\n";
  ReportOptions sweep = options;
  EXPECT_THAT(fx::inputErrorOf([&] { writeReport(path("sweep"), sweep); }),
              HasSubstr("--compare needs two eval run folders"));
  EXPECT_FALSE(fs::exists(path("sweep/report")));
}

TEST_F(Report, AMalformedSummaryNamesTheFile) {
  fs::create_directories(path("run"));
  std::ofstream(path("run/episodes.jsonl")) << "";
  std::ofstream(path("run/summary.json")) << "{\"mode\": ";
  EXPECT_THAT(fx::inputErrorOf([&] { writeReport(path("run")); }),
              HasSubstr(path("run/summary.json")));
}

}  // namespace
}  // namespace navbridge::bridge
