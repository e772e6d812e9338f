// End-to-end: `navbridge eval --observations rendered|lookup` with a cmd: agent of protocol
// version 3 that asks for features (tests/agent/misbehaving_agent.py log ... 3 features): what it
// is sent, and the settings a run cannot honour, refused with exit 2 naming the option.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "agent/directions.h"
#include "bridge/features/feature_file.h"
#include "sim/core/base64.h"
#include "sim/core/json_input.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

const std::string kSrc = navbridge::testing::sourceDir();
const std::string kWorld = kSrc + "/worlds/house0001";
const std::string kLogAgent = "cmd:python3 " + kSrc + "/tests/agent/misbehaving_agent.py log ";

std::string nb() { return "env -u DISPLAY " + navbridge::testing::navbridgeCommand(); }

class ObservationsCli : public navbridge::testing::TempDirTest {
 protected:
  std::string config() {
    const std::string p = path("small.yaml");
    if (!std::ifstream(p)) std::ofstream(p) << "width: 32\nheight: 24\nvfov_deg: 60\n";
    return p;
  }
  // house0001's features, every node (navbridge features), once per test.
  std::string featureFile() {
    const std::string p = path("features.tsv");
    if (std::ifstream(p)) return p;
    const auto r =
        runCommand(nb() + " features --world " + shellQuote(kWorld) + " --render-config " +
                   shellQuote(config()) + " --quiet --format tsv --out " + shellQuote(p));
    EXPECT_EQ(r.status, 0) << r.output;
    return p;
  }
  navbridge::testing::CommandResult eval(const std::string& args, const std::string& agent,
                                         const std::string& out = "run") {
    return runCommand(nb() + " eval --quiet --world " + shellQuote(kWorld) +
                      " --episode-set val_seen_r2r --mode teleport --max-episodes 3 --threads 1 " +
                      args + " --agent " + shellQuote(agent) + " --out " + shellQuote(path(out)));
  }
  std::vector<Json> messages(const std::string& log) {
    return parseJsonLines(readFileText(log), log);
  }
};

TEST_F(ObservationsCli, LookupSendsTheLocalisedNodesRowsOfTheFeatureFile) {
  const std::string file = featureFile();
  const bridge::FeatureFile tsv = bridge::readFeaturesTsv(file);
  std::map<std::string, const std::vector<float>*> rows;
  for (const auto& n : tsv.nodes) rows[n.viewpoint] = &n.values;
  const std::string log = path("log.jsonl");
  const auto r = eval("--observations lookup --feature-file " + shellQuote(file),
                      kLogAgent + log + " 3 features");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto ms = messages(log);
  ASSERT_GT(ms.size(), 3u);
  const std::size_t d = static_cast<std::size_t>(tsv.info.size);
  EXPECT_EQ(d, 128u);
  for (const Json& m : ms) {
    ASSERT_EQ(m.at("features").at("source"), "lookup");
    ASSERT_EQ(m.at("features").at("size"), static_cast<int>(d));
    const std::vector<float>& node = *rows.at(m.at("viewpoint").get<std::string>());
    const auto views = float32FromBase64(m.at("features").at("views").get<std::string>());
    ASSERT_TRUE(views.has_value());
    EXPECT_EQ(*views, node);
    for (const Json& c : m.at("candidates")) {
      const int bin =
          agent::directionBin(m.at("heading").get<double>() + c.at("heading").get<double>(),
                              c.at("elevation").get<double>());
      const auto f = float32FromBase64(c.at("feature").get<std::string>());
      ASSERT_TRUE(f.has_value());
      EXPECT_EQ(*f, std::vector<float>(node.begin() + static_cast<std::ptrdiff_t>(bin * d),
                                       node.begin() + static_cast<std::ptrdiff_t>((bin + 1) * d)));
    }
  }
  // run.json names the file, so that --resume notices another.
  EXPECT_THAT(readFileText(path("run/run.json")), HasSubstr("features.tsv (fnv1a"));
}

TEST_F(ObservationsCli, RenderedSendsTheViewsAtTheBodyAndRenderIsItsAlias) {
  for (const std::string& how : {std::string("--observations rendered"), std::string("--render")}) {
    const std::string log = path("log" + std::to_string(how.size()) + ".jsonl");
    const auto r = eval(how + " --render-config " + shellQuote(config()),
                        kLogAgent + log + " 3 features", "run" + std::to_string(how.size()));
    ASSERT_EQ(r.status, 0) << r.output;
    const auto ms = messages(log);
    ASSERT_GT(ms.size(), 3u);
    for (const Json& m : ms) {
      ASSERT_EQ(m.at("features").at("source"), "rendered") << how;
      const auto views = float32FromBase64(m.at("features").at("views").get<std::string>());
      ASSERT_TRUE(views.has_value());
      ASSERT_EQ(views->size(), 36u * 128u);
      double sum = 0;
      for (float v : *views) sum += v;
      EXPECT_GT(sum, 0.0);  // the colour histograms alone sum to 36
      for (const Json& c : m.at("candidates"))
        EXPECT_EQ(float32FromBase64(c.at("feature").get<std::string>())->size(), 128u);
    }
  }
}

TEST_F(ObservationsCli, SettingsTheRunCannotHonourAreRefusedNamingTheOption) {
  const std::string agent = kLogAgent + path("x.jsonl") + " 3 features";
  struct Case {
    std::string args, message;
  };
  const std::string file = featureFile();
  // The file without one node.
  const std::string partial = path("partial.tsv");
  {
    std::ifstream in(file);
    std::ofstream out(partial);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (first) {
        first = false;
        continue;
      }
      out << line << '\n';
    }
  }
  const std::string dropped = bridge::readFeaturesTsv(file).nodes.front().viewpoint;
  const std::vector<Case> cases = {
      {"--observations lookup", "--observations: lookup needs --feature-file PATH"},
      {"--feature-file " + shellQuote(file), "--feature-file: needs --observations lookup"},
      {"--observations pixels", "--observations: expected none, rendered or lookup, got 'pixels'"},
      {"--render --observations none",
       "--render: is --observations rendered; it contradicts --observations none"},
      {"--observations lookup --feature-file " + shellQuote(file) + " --features builtin",
       "--features: lookup features come from --feature-file"},
      {"--observations lookup --feature-file " + shellQuote(path("absent.tsv")),
       "absent.tsv: no such file"},
      {"--observations lookup --feature-file " + shellQuote(partial),
       "house0001_" + dropped + ": no features for this node"},
      {"--candidates sideways",
       "--candidates: expected graph-camera or body-camera, got 'sideways'"},
  };
  for (const Case& c : cases) {
    const auto r = eval(c.args, agent, "bad");
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
  }
  // An agent asking for features in a run without them fails its episodes, saying why.
  const auto r = eval("--allow-errors", agent, "none");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(readFileText(path("none/episodes.jsonl")),
              HasSubstr("asked for features in its hello, but this run has none"));
}

}  // namespace
}  // namespace navbridge
