#include "agent/oracle_agent.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

namespace navbridge::agent {
namespace {

// A line graph a - b - c - d plus a branch b - x.
class LineGraph : public GraphView {
 public:
  std::vector<std::string> shortestPath(const std::string& from,
                                        const std::string& to) const override {
    const std::string order = "abcd";
    if (from == "x") {
      auto rest = shortestPath("b", to);
      rest.insert(rest.begin(), "x");
      return rest;
    }
    const auto i = order.find(from[0]);
    const auto j = order.find(to[0]);
    std::vector<std::string> out;
    if (i <= j) {
      for (auto k = i; k <= j; ++k) out.push_back(std::string(1, order[k]));
    } else {
      for (auto k = i + 1; k-- > j;) out.push_back(std::string(1, order[k]));
    }
    return out;
  }
  double distance(const std::string& a, const std::string& b) const override {
    return static_cast<double>(shortestPath(a, b).size()) - 1.0;
  }
};

Observation at(const std::string& vp, std::vector<std::string> candidates) {
  Observation o;
  o.viewpoint_id = vp;
  for (auto& c : candidates) o.candidates.push_back({c, 0.0, 0.0, 1.0});
  return o;
}

TEST(OracleAgent, FollowsTheReferenceThenTheShortestPathBack) {
  const LineGraph g;
  OracleAgent a(g, {"a", "b", "c", "d"});
  a.reset({"1_0", "s", "go", "a", 0.0, 1});
  EXPECT_EQ(a.act(at("a", {"b"})).candidate, 0);
  EXPECT_EQ(a.act(at("b", {"a", "x", "c"})).candidate, 2);
  // Displaced onto the branch: back along the shortest path to the goal.
  EXPECT_EQ(a.act(at("x", {"b"})).candidate, 0);
  EXPECT_EQ(a.target(), "b");
  EXPECT_TRUE(a.act(at("d", {"c"})).stop);
  // The node it wants is not offered: it stops rather than guess.
  EXPECT_TRUE(a.act(at("c", {"b"})).stop);
}

// A diamond s - p - g, s - q - g: two equal routes to the goal.
class DiamondGraph : public GraphView {
 public:
  std::vector<std::string> shortestPath(const std::string& from,
                                        const std::string& to) const override {
    if (from == to) return {from};
    if (from == "s" && to == "g") return {"s", "p", "g"};
    if (to == "g") return {from, "g"};
    return {from, "s", to};
  }
  double distance(const std::string& a, const std::string& b) const override {
    return static_cast<double>(shortestPath(a, b).size()) - 1.0;
  }
};

TEST(OracleAgent, AMoveThatLeftItInPlaceIsNotRetriedFromThatPose) {
  const DiamondGraph g;
  OracleAgent a(g, {"s", "p", "g"});
  a.reset({"1_0", "s", "go", "s", 0.0, 1});
  EXPECT_EQ(a.act(at("s", {"p", "q"})).candidate, 0);
  // The move to p left the body where it was (same node, same heading): the other route.
  EXPECT_EQ(a.act(at("s", {"p", "q"})).candidate, 1);
  EXPECT_EQ(a.target(), "q");
  // That failed too: no candidate left that is closer to the goal, so it stops and says why.
  const Action stop = a.act(at("s", {"p", "q"}));
  EXPECT_TRUE(stop.stop);
  EXPECT_NE(stop.reason.find("failed from this pose"), std::string::npos) << stop.reason;
  // From another heading the failed move is worth trying again.
  a.reset({"1_0", "s", "go", "s", 0.0, 1});
  EXPECT_EQ(a.act(at("s", {"p", "q"})).candidate, 0);
  Observation turned = at("s", {"p", "q"});
  turned.heading_rad = 0.5;
  EXPECT_EQ(a.act(turned).candidate, 0);
}

TEST(OracleAgent, AFailedMoveDoesNotMakeItStopWhereAnotherCandidateIsNoCloser) {
  const LineGraph g;
  OracleAgent a(g, {"a", "b", "c", "d"});
  a.reset({"1_0", "s", "go", "a", 0.0, 1});
  EXPECT_EQ(a.act(at("b", {"a", "x", "c"})).candidate, 2);
  // a and x are farther from d than b: moving there would be no progress.
  const Action stop = a.act(at("b", {"a", "x", "c"}));
  EXPECT_TRUE(stop.stop);
  EXPECT_FALSE(stop.reason.empty());
}

TEST(NoisyOracleAgent, ZeroNoiseIsTheOracleAndNoiseIsSeeded) {
  const LineGraph g;
  NoisyOracleAgent exact(g, {"a", "b", "c", "d"}, 0.0);
  exact.reset({"1_0", "s", "go", "a", 0.0, 5});
  EXPECT_EQ(exact.act(at("b", {"a", "x", "c"})).candidate, 2);
  std::map<int, int> picks;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    NoisyOracleAgent noisy(g, {"a", "b", "c", "d"}, 1.0);
    noisy.reset({"1_0", "s", "go", "a", 0.0, seed});
    const Action act = noisy.act(at("b", {"a", "x", "c"}));
    ASSERT_FALSE(act.stop);
    ++picks[act.candidate];
    NoisyOracleAgent twin(g, {"a", "b", "c", "d"}, 1.0);
    twin.reset({"1_0", "s", "go", "a", 0.0, seed});
    EXPECT_EQ(twin.act(at("b", {"a", "x", "c"})).candidate, act.candidate);
  }
  EXPECT_EQ(picks.count(2), 0u);  // never the oracle's own choice
  EXPECT_GT(picks[0], 50);
  EXPECT_GT(picks[1], 50);
}

}  // namespace
}  // namespace navbridge::agent
