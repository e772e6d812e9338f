#include "agent/replay_agent.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "sim/core/angles.h"

namespace navbridge::agent {
namespace {

Observation at(const std::string& vp, std::vector<std::string> candidates) {
  Observation o;
  o.viewpoint_id = vp;
  for (auto& c : candidates) o.candidates.push_back({c, 0.0, 0.0, 1.0});
  return o;
}

TEST(ReplayAgent, FollowsThePathAndSkipsRepeats) {
  ReplayAgent a({"s", "s", "a", "a", "b"});
  a.reset({"1_0", "scan", "go", "s", 0.0, 0});
  Action act = a.act(at("s", {"x", "a"}));
  EXPECT_FALSE(act.stop);
  EXPECT_EQ(act.candidate, 1);
  act = a.act(at("a", {"b", "s"}));
  EXPECT_EQ(act.candidate, 0);
  act = a.act(at("b", {"a"}));
  EXPECT_TRUE(act.stop);
  EXPECT_FALSE(a.diverged());
}

TEST(ReplayAgent, StopsAndSaysSoWhenTheNextNodeIsNotACandidate) {
  ReplayAgent a({"s", "a", "b"});
  a.reset({"1_0", "scan", "go", "s", 0.0, 0});
  EXPECT_TRUE(a.act(at("s", {"x", "y"})).stop);
  EXPECT_TRUE(a.diverged());
  a.reset({"1_0", "scan", "go", "s", 0.0, 0});
  EXPECT_FALSE(a.diverged());
}

TEST(RandomAgent, SameSeedSameChoices) {
  RandomAgent a(0.2), b(0.2);
  a.reset({"1_0", "scan", "go", "s", 0.0, 42});
  b.reset({"1_0", "scan", "go", "s", 0.0, 42});
  const Observation o = at("s", {"p", "q", "r"});
  int moves = 0;
  for (int i = 0; i < 100; ++i) {
    const Action x = a.act(o);
    const Action y = b.act(o);
    EXPECT_EQ(x.stop, y.stop);
    EXPECT_EQ(x.candidate, y.candidate);
    if (!x.stop) {
      ++moves;
      EXPECT_GE(x.candidate, 0);
      EXPECT_LT(x.candidate, 3);
    }
  }
  EXPECT_GT(moves, 60);
  EXPECT_LT(moves, 100);
  EXPECT_TRUE(a.act(at("s", {})).stop);
}

// Candidates with relative headings (degrees): the walker's view of a node.
Observation around(const std::string& vp,
                   const std::vector<std::pair<std::string, double>>& candidates) {
  Observation o;
  o.viewpoint_id = vp;
  for (const auto& [id, deg] : candidates)
    o.candidates.push_back({id, deg * kPi / 180.0, 0.0, 1.0});
  return o;
}

TEST(WalkerAgent, GoesStraightestToUnvisitedNodesAndStopsAfterItsMoves) {
  WalkerAgent w(3);
  w.reset({"1_0", "scan", "ignored", "s", 0.0, 0});
  // The straightest candidate, whatever the instruction says.
  EXPECT_EQ(w.act(around("s", {{"a", 40.0}, {"b", -10.0}, {"c", 90.0}})).candidate, 1);
  // Never back to where it stood (s), even when that is straight ahead.
  EXPECT_EQ(w.act(around("b", {{"s", 0.0}, {"d", -120.0}, {"e", 60.0}})).candidate, 2);
  // Ties go to the lower index.
  EXPECT_EQ(w.act(around("e", {{"f", 30.0}, {"g", -30.0}})).candidate, 0);
  // Three moves made: it stops.
  EXPECT_TRUE(w.act(around("f", {{"h", 0.0}})).stop);
  // A new episode starts afresh; only visited candidates: stop.
  w.reset({"2_0", "scan", "", "s", 0.0, 0});
  EXPECT_EQ(w.act(around("s", {{"a", 5.0}})).candidate, 0);
  EXPECT_TRUE(w.act(around("a", {{"s", 0.0}})).stop);
}

}  // namespace
}  // namespace navbridge::agent
