// End-to-end: `navbridge eval --agent cmd:...` with the example agents of docs/examples and a
// crashing agent, and `--agent dagger`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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

class ExternalAgentCli : public navbridge::testing::TempDirTest {
 protected:
  navbridge::testing::CommandResult eval(const std::string& agent, const std::string& out) {
    return runCommand(navbridge::testing::navbridgeCommand() + " eval --quiet --world " +
                      shellQuote(kSrc + "/worlds/house0002") +
                      " --episode-set val_seen_r2r --mode teleport --max-episodes 10 --agent " +
                      shellQuote(agent) + " --out " + shellQuote(path(out)));
  }
  Json summary(const std::string& out) {
    return parseJson(readFileText(path(out + "/summary.json")), "summary.json");
  }
};

TEST_F(ExternalAgentCli, ExampleOracleMatchesTheOracleAndDaggerToo) {
  auto r = eval("oracle", "oracle");
  ASSERT_EQ(r.status, 0) << r.output;
  r = eval("cmd:python3 " + kSrc + "/docs/examples/oracle_agent.py", "external");
  ASSERT_EQ(r.status, 0) << r.output;
  r = eval("dagger", "dagger");
  ASSERT_EQ(r.status, 0) << r.output;
  const double sr = summary("oracle")["discrete"]["success"].get<double>();
  EXPECT_EQ(summary("external")["discrete"]["success"].get<double>(), sr);
  EXPECT_EQ(summary("dagger")["discrete"]["success"].get<double>(), sr);
  EXPECT_EQ(summary("external")["agent"], "cmd:python3 " + kSrc + "/docs/examples/oracle_agent.py");
}

TEST_F(ExternalAgentCli, ACrashingAgentFailsItsEpisodesAndTheRunFinishes) {
  // `python3 -c` cannot be given code with spaces (no quoting); a missing script crashes at once.
  // Every episode errored: the run finishes, writes everything, says so and exits 1.
  const auto r = eval("cmd:python3 " + path("missing.py"), "crash");
  ASSERT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("10 of 10 episodes errored"));
  const Json s = summary("crash");
  EXPECT_EQ(s["episodes"], 10);
  EXPECT_EQ(s["outcomes"]["episode-error"], 10);
  EXPECT_EQ(s["errored"]["count"], 10);
  EXPECT_EQ(s["discrete"]["success"], 0.0);
  const auto lines = readFileText(path("crash/episodes.jsonl"));
  EXPECT_THAT(lines, HasSubstr("exited with status 2"));
}

TEST_F(ExternalAgentCli, AnAgentWhoseHelloNamesASpaceOffTheGraphNeedsARobotAndActsInIt) {
  // No quoting in cmd: (no spaces in the JSON arguments); tests/agent/space_agent.py.
  const std::string agent = "cmd:python3 " + kSrc + "/tests/agent/space_agent.py " +
                            path("steps.jsonl") +
                            R"( {"action_space":"lowlevel"} {"action":"turn_right"} 2)";
  auto r = eval(agent, "norobot");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--robot: required for agents of the lowlevel action space"));
  r = runCommand(navbridge::testing::navbridgeCommand() + " eval --quiet --world " +
                 shellQuote(kSrc + "/worlds/house0002") +
                 " --episode-set val_seen_r2r --mode kinematic --max-episodes 2 --robot " +
                 shellQuote(kSrc + "/configs/robots/vlnce.yaml") + " --agent " + shellQuote(agent) +
                 " --out " + shellQuote(path("lowlevel")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(summary("lowlevel")["action_space"], "lowlevel");
  EXPECT_EQ(summary("lowlevel")["outcomes"].value("episode-error", 0), 0);
  // Images in a run that does not render: refused at the hello, before any episode.
  r = eval("cmd:python3 " + kSrc + "/tests/agent/space_agent.py " + path("steps.jsonl") +
               R"( {"images":["rgb"]} {"action":"stop"})",
           "images");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("asked for \"images\" in its hello, but this run renders none: "
                                  "run it with --observations rendered (or --render)"));
}

}  // namespace
}  // namespace navbridge
