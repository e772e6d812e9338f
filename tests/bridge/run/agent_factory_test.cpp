// Agents by name (bridge/run/agent_factory.h): every spec makes its kind of agent, bad specs
// and missing data fail at construction naming `--agent` or the file, and only marval: needs
// views.

#include "bridge/run/agent_factory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "bridge/run/nav_graph_view.h"
#include "sim/core/error.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

using ::testing::HasSubstr;
namespace fx = navbridge::testing;

Episode episode(const std::string& id, const std::vector<int>& path) {
  Episode e;
  e.instr_id = id;
  e.scan = "grid";
  for (int i : path) e.path.push_back(fx::vpId(i));
  return e;
}

class AgentFactoryTest : public fx::TempDirTest {
 protected:
  std::unique_ptr<NavGraph> graph_ = fx::makeGrid4x3();
  NavGraphView view_{*graph_};
  std::vector<Episode> episodes_ = {episode("1_0", {0, 1, 2}), episode("2_0", {4, 5, 9})};

  std::string agentName(const std::string& spec) const {
    const AgentFactory f(spec, episodes_);
    EXPECT_EQ(f.spec(), spec);
    const auto a = f.make(episodes_[0], view_);
    return a ? a->name() : "null";
  }
  // "source: field: message" of the InputError constructing a factory from `spec` throws.
  std::string errorOf(const std::string& spec) const {
    return fx::inputErrorOf([&] { AgentFactory(spec, episodes_); });
  }
};

TEST_F(AgentFactoryTest, EverySpecMakesItsKindOfAgent) {
  EXPECT_EQ(agentName("oracle"), "oracle");
  EXPECT_EQ(agentName("random"), "random");
  EXPECT_EQ(agentName("walker"), "walker");
  EXPECT_EQ(agentName("walker:3"), "walker");
  EXPECT_EQ(agentName("noisy:0.25"), "noisy-oracle");
  EXPECT_EQ(agentName("noisy:0"), "noisy-oracle");
  EXPECT_EQ(agentName("noisy:1"), "noisy-oracle");
  EXPECT_EQ(agentName("dagger"), "dagger-expert");
  EXPECT_EQ(agentName("expert"), "dagger-expert");
  EXPECT_EQ(agentName("cmd:/usr/bin/python3 agent.py"), "cmd:python3");
  EXPECT_EQ(agentName("cmd@2.5:python3 x.py"), "cmd:python3");
  EXPECT_EQ(agentName("oracle-lowlevel"), "oracle-lowlevel");
  EXPECT_EQ(agentName("oracle-lowlevel:1.5"), "oracle-lowlevel");
  EXPECT_EQ(agentName("oracle-waypoint"), "oracle-waypoint");
  EXPECT_EQ(AgentFactory::actionSpaceOf("oracle-lowlevel:1.5"), agent::ActionSpace::kLowLevel);
  EXPECT_EQ(AgentFactory::actionSpaceOf("oracle-waypoint"), agent::ActionSpace::kWaypoint);
  EXPECT_EQ(AgentFactory::actionSpaceOf("oracle"), agent::ActionSpace::kGraph);
}

TEST_F(AgentFactoryTest, TheOracleItMakesFollowsTheEpisodesPath) {
  const AgentFactory f("oracle", episodes_);
  const auto a = f.make(episodes_[1], view_);
  a->reset({episodes_[1].instr_id, "grid", "", fx::vpId(4), 0.0, 1});
  agent::Observation obs;
  obs.viewpoint_id = fx::vpId(4);
  for (int n : {0, 5, 8}) {
    agent::Candidate c;
    c.viewpoint_id = fx::vpId(n);
    obs.candidates.push_back(c);
  }
  const agent::Action act = a->act(obs);
  EXPECT_FALSE(act.stop);
  EXPECT_EQ(act.candidate, 1);  // node 5, the next node of the path 4 -> 5 -> 9
}

TEST_F(AgentFactoryTest, ReplayNeedsATrajectoryForEveryEpisode) {
  std::ofstream(path("sub.json")) << R"([{"instr_id": "1_0", "trajectory": [[")" << fx::vpId(0)
                                  << R"(", 0, 0]]},)"
                                  << R"( {"instr_id": "2_0", "trajectory": [[")" << fx::vpId(4)
                                  << R"(", 0, 0]]}])";
  EXPECT_EQ(agentName("replay:" + path("sub.json")), "replay");
  std::ofstream(path("part.json"))
      << R"([{"instr_id": "1_0", "trajectory": [[")" << fx::vpId(0) << R"(", 0, 0]]}])";
  EXPECT_EQ(errorOf("replay:" + path("part.json")),
            path("part.json") + ": no trajectory for episode 2_0");
  EXPECT_THAT(errorOf("replay:" + path("absent.json")), HasSubstr(path("absent.json")));
}

TEST_F(AgentFactoryTest, BadSpecsNameTheAgentOption) {
  EXPECT_EQ(errorOf("noisy:1.5"), "--agent: noisy:P needs a probability P in [0, 1], got 1.5");
  EXPECT_EQ(errorOf("noisy:"), "--agent: noisy:P needs a probability P in [0, 1], got ");
  EXPECT_EQ(errorOf("noisy:often"), "--agent: noisy:P needs a probability P in [0, 1], got often");
  EXPECT_EQ(errorOf("cmd:"), "--agent: cmd:PROGRAM needs a program");
  EXPECT_EQ(errorOf("walker:0"), "--agent: walker:N needs a number of moves N in 1..1000, got 0");
  EXPECT_EQ(errorOf("walker:x"), "--agent: walker:N needs a number of moves N in 1..1000, got x");
  EXPECT_THAT(errorOf("cmd@:python3"), HasSubstr("--agent: cmd@S:PROGRAM needs a timeout S"));
  EXPECT_THAT(errorOf("cmd@-1:python3"), HasSubstr("needs a timeout S in seconds (> 0)"));
  EXPECT_THAT(errorOf("cmd@2"), HasSubstr("needs a timeout S"));
  EXPECT_EQ(errorOf("marval:"), "--agent: marval:CHECKPOINT needs a file");
  EXPECT_THAT(errorOf("oracle-lowlevel:near"),
              HasSubstr("--agent: oracle-lowlevel:R needs a goal radius R in metres"));
  EXPECT_THAT(errorOf("oracle-waypoint:0"), HasSubstr("oracle-waypoint:R needs a goal radius"));
  EXPECT_THAT(errorOf("oracle-lowlevelx"), HasSubstr("needs a goal radius"));
  EXPECT_THAT(errorOf("marval:" + path("absent.pt")), HasSubstr("not found"));
  const std::string unknown = errorOf("smart");
  EXPECT_THAT(unknown, HasSubstr("--agent: expected oracle, random, walker, noisy:P, replay:FILE"));
  EXPECT_THAT(unknown, HasSubstr("got smart"));
  EXPECT_THAT(errorOf("Oracle"), HasSubstr("got Oracle"));
}

TEST_F(AgentFactoryTest, OnlyMarvalNeedsViews) {
  for (const char* spec : {"oracle", "random", "noisy:0.1", "dagger", "cmd:x", "replay:x"}) {
    EXPECT_FALSE(AgentFactory::viewsNeeded(spec).has_value()) << spec;
  }
  EXPECT_THAT(fx::inputErrorOf([&] { AgentFactory::viewsNeeded("marval:" + path("absent.pt")); }),
              HasSubstr("not found"));
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
#endif
  const auto views =
      AgentFactory::viewsNeeded("marval:" + fx::sourceDir() + "/agent/models/marval_tiny.pt");
  ASSERT_TRUE(views.has_value());
  EXPECT_GT(views->width, 0);
  EXPECT_GT(views->height, 0);
  EXPECT_FALSE(views->extractor.empty());
  // The factory loads the checkpoint once and makes MARVAL agents of it.
  const AgentFactory f("marval:" + fx::sourceDir() + "/agent/models/marval_tiny.pt", episodes_);
  EXPECT_EQ(f.make(episodes_[0], view_)->name(), "marval");
}

TEST(AgentFactoryHelp, NamesEveryKind) {
  for (const char* kind : {"oracle", "random", "walker", "noisy:P", "replay:FILE", "dagger",
                           "expert", "cmd:PROGRAM", "cmd@S", "marval:CHECKPOINT"}) {
    EXPECT_THAT(AgentFactory::kHelp, HasSubstr(kind));
  }
}

}  // namespace
}  // namespace navbridge::bridge
