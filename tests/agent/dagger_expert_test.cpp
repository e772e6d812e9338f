#include "agent/dagger_expert.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/run/nav_graph_view.h"
#include "bridge/world/world.h"
#include "tests/common/test_data.h"

namespace navbridge::agent {
namespace {

using bridge::NavGraph;
using bridge::NavGraphView;

std::vector<std::string> ids(const NavGraph& g, const std::vector<int>& path) {
  std::vector<std::string> out;
  for (int i : path) out.push_back(g.viewpointId(i));
  return out;
}

bool contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// A start-goal pair with a shortest path of at least `min_nodes` nodes (deterministic: the first
// in index order).
std::vector<int> longShortestPath(const NavGraph& g, std::size_t min_nodes) {
  for (int s = 0; s < g.size(); ++s) {
    for (int t = 0; t < g.size(); ++t) {
      if (!g.included(s) || !g.included(t)) continue;
      auto p = g.shortestPath(s, t);
      if (p.size() >= min_nodes) return p;
    }
  }
  return {};
}

// A neighbour of some node of `path` (not its last) that is not on the path.
std::pair<int, int> offPathNeighbour(const NavGraph& g, const std::vector<int>& path) {
  for (std::size_t k = 1; k + 1 < path.size(); ++k) {
    for (int j : g.neighbours(path[k])) {
      if (!contains(path, j)) return {j, static_cast<int>(k)};
    }
  }
  return {-1, -1};
}

class Mp3dExpert : public ::testing::Test {
 protected:
  void SetUp() override {
    NAVBRIDGE_REQUIRE_MP3D();
    graph_ = bridge::loadConnectivityFile(navbridge::testing::mp3dConnectivityDir() +
                                          "/17DRP5sb8fy_connectivity.json");
    view_ = std::make_unique<NavGraphView>(*graph_);
  }
  std::unique_ptr<NavGraph> graph_;
  std::unique_ptr<NavGraphView> view_;
};

TEST_F(Mp3dExpert, OnTheReferenceItTakesTheNextReferenceNode) {
  const NavGraph& g = *graph_;
  const auto path = longShortestPath(g, 6);
  ASSERT_GE(path.size(), 6u);
  DaggerExpert expert(*view_, ids(g, path));
  EXPECT_TRUE(expert.referenceIsShortest());
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const ExpertAction a = expert.nextAction(g.viewpointId(path[k]));
    EXPECT_EQ(a.kase, ExpertCase::kOnReference);
    EXPECT_EQ(a.next, g.viewpointId(path[k + 1]));
  }
  const ExpertAction at_goal = expert.nextAction(g.viewpointId(path.back()));
  EXPECT_EQ(at_goal.kase, ExpertCase::kStop);
  EXPECT_TRUE(at_goal.next.empty());
}

TEST_F(Mp3dExpert, OffAShortestReferenceItTakesTheShortestPathToTheGoal) {
  const NavGraph& g = *graph_;
  const auto path = longShortestPath(g, 6);
  const auto [off, k] = offPathNeighbour(g, path);
  ASSERT_GE(off, 0);
  DaggerExpert expert(*view_, ids(g, path));
  const ExpertAction a = expert.nextAction(g.viewpointId(off));
  EXPECT_EQ(a.kase, ExpertCase::kShortestToGoal);
  const auto to_goal = g.shortestPath(off, path.back());
  ASSERT_GE(to_goal.size(), 2u);
  EXPECT_EQ(a.next, g.viewpointId(to_goal[1]));
  EXPECT_EQ(a.toward, g.viewpointId(path.back()));
  EXPECT_EQ(daggerExpertAction(*view_, ids(g, path), g.viewpointId(off)).next, a.next);
}

TEST_F(Mp3dExpert, OffANonShortestReferenceItReturnsToTheClosestReferenceNode) {
  const NavGraph& g = *graph_;
  // A detour: start -> m -> goal with m well off the direct path, then a node x off that
  // reference whose closest reference node is not the goal, and from which going back to the
  // reference differs from heading for the goal.
  const auto direct = longShortestPath(g, 5);
  const int s = direct.front();
  const int t = direct.back();
  bool found = false;
  for (int m = 0; m < g.size() && !found; ++m) {
    if (!g.included(m) || contains(direct, m)) continue;
    if (g.distance(s, m) + g.distance(m, t) < g.distance(s, t) + 3.0) continue;
    std::vector<int> ref = g.shortestPath(s, m);
    const auto back = g.shortestPath(m, t);
    ref.insert(ref.end(), back.begin() + 1, back.end());
    DaggerExpert expert(*view_, ids(g, ref));
    ASSERT_FALSE(expert.referenceIsShortest());
    for (int x = 0; x < g.size(); ++x) {
      if (!g.included(x) || contains(ref, x) || !std::isfinite(g.distance(x, t))) continue;
      // The closest reference node, ties to the later one (computed independently).
      std::size_t best = ref.size() - 1;
      for (std::size_t i = 0; i < ref.size(); ++i) {
        if (g.distance(x, ref[i]) <= g.distance(x, ref[best]) &&
            (g.distance(x, ref[i]) < g.distance(x, ref[best]) || i > best))
          best = i;
      }
      if (best + 1 == ref.size()) continue;
      const auto to_ref = g.shortestPath(x, ref[best]);
      const auto to_goal = g.shortestPath(x, t);
      if (to_ref.size() < 2 || to_goal.size() < 2 || to_ref[1] == to_goal[1]) continue;
      const ExpertAction a = expert.nextAction(g.viewpointId(x));
      EXPECT_EQ(a.kase, ExpertCase::kBackToReference);
      EXPECT_EQ(a.toward, g.viewpointId(ref[best]));
      EXPECT_EQ(a.next, g.viewpointId(to_ref[1]));
      // Following the expert from x returns to the reference, then follows it to the goal.
      std::string at = g.viewpointId(x);
      std::vector<std::string> walk{at};
      for (int guard = 0; guard < 200; ++guard) {
        const ExpertAction step = expert.nextAction(at);
        if (step.next.empty()) break;
        at = step.next;
        walk.push_back(at);
      }
      EXPECT_EQ(walk.back(), g.viewpointId(t));
      EXPECT_NE(std::find(walk.begin(), walk.end(), g.viewpointId(ref[best])), walk.end());
      found = true;
      break;
    }
  }
  EXPECT_TRUE(found) << "no detour reference with a distinguishing node in 17DRP5sb8fy";
}

// On a bundled world (no ../shared needed): the expert as an agent in teleport mode reaches
// every goal of the episode set, and from a displaced start follows case (b).
TEST(DaggerExpertWorld, PlaysTheReferenceOnABundledWorld) {
  bridge::WorldLoadOptions wo;
  wo.load_mesh = false;
  const bridge::World w =
      bridge::loadWorld(navbridge::testing::sourceDir() + "/worlds/house0001", wo);
  const auto episodes = bridge::loadEpisodes(w.episodesPath("val_seen_r2r"));
  ASSERT_FALSE(episodes.empty());
  bridge::EmbodiedWorld ew;
  ew.name = w.name();
  ew.graph = w.graph.get();
  bridge::BridgeConfig cfg;
  cfg.mode = bridge::BridgeMode::kTeleport;
  bridge::EpisodeRunner runner(ew, cfg);
  const NavGraphView view(*w.graph);
  for (const auto& e : episodes) {
    DaggerExpertAgent expert(view, e.path);
    const auto rec = runner.run(e, expert, 1);
    EXPECT_EQ(rec.end, bridge::EpisodeEnd::kStop);
    EXPECT_EQ(rec.discrete.success, 1.0) << e.instr_id;
    EXPECT_EQ(rec.discrete_path, e.path) << e.instr_id;
  }
  const NavGraph& g = *w.graph;
  DaggerExpert expert(view, episodes.front().path);
  std::vector<int> ref;
  for (const auto& id : episodes.front().path) ref.push_back(*g.find(id));
  const auto [off, k] = offPathNeighbour(g, ref);
  if (off >= 0 && expert.referenceIsShortest()) {
    const ExpertAction a = expert.nextAction(g.viewpointId(off));
    EXPECT_EQ(a.kase, ExpertCase::kShortestToGoal);
    EXPECT_EQ(a.next, g.viewpointId(g.shortestPath(off, ref.back())[1]));
  }
}

}  // namespace
}  // namespace navbridge::agent
