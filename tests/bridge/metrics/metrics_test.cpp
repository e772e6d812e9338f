#include "bridge/metrics/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tests/common/graph_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::makeGraph;
using navbridge::testing::makeGrid4x3;

constexpr double kInf = kInfDistance;

// Node (x, y) of the 4x3 grid.
int at(int x, int y) { return x + 4 * y; }

void expectNoNan(const EpisodeMetrics& m) {
  for (double v : {m.trajectory_length, m.navigation_error, m.oracle_error, m.success,
                   m.oracle_success, m.spl, m.spl_ref_length, m.ndtw, m.sdtw, m.cls}) {
    EXPECT_FALSE(std::isnan(v));
  }
}

// ---------------------------------------------------------------------------------------------
// The R4R doctests (spec §5.1, §5.2) on the 4x3 unit grid.

TEST(Metrics, R4rDtwDoctest) {
  auto g = makeGrid4x3();
  const std::vector<int> p = {at(0, 0), at(1, 0), at(2, 0), at(3, 0)};
  const std::vector<int> r = {at(0, 0), at(1, 0), at(2, 1), at(3, 2)};
  // Matching the two paths node by node costs 0 + 0 + d((2,0),(2,1)) + d((3,0),(3,2)) = 3, and
  // no warp is cheaper. nDTW = exp(-3 / (4 * 3)) = exp(-0.25).
  EXPECT_DOUBLE_EQ(dtw(*g, p, r), 3.0);
  EXPECT_DOUBLE_EQ(ndtw(*g, p, r), 0.77880078307140488);
  EXPECT_DOUBLE_EQ(ndtw(*g, p, r), std::exp(-0.25));

  // NE = d((3,0), (3,2)) = 2 < 3, so SDTW = nDTW.
  const EpisodeMetrics m = scoreEpisode(*g, r, p);
  EXPECT_EQ(m.success, 1.0);
  EXPECT_DOUBLE_EQ(m.navigation_error, 2.0);
  EXPECT_DOUBLE_EQ(m.ndtw, 0.77880078307140488);
  EXPECT_DOUBLE_EQ(m.sdtw, 0.77880078307140488);

  // P = the first two nodes: NE = d((1,0), (3,2)) = 4 >= 3, so SDTW = 0.
  const EpisodeMetrics m2 = scoreEpisode(*g, r, {p[0], p[1]});
  EXPECT_DOUBLE_EQ(m2.navigation_error, 4.0);
  EXPECT_EQ(m2.success, 0.0);
  EXPECT_GT(m2.ndtw, 0.0);
  EXPECT_EQ(m2.sdtw, 0.0);
}

TEST(Metrics, R4rClsDoctest) {
  auto g = makeGrid4x3();
  const std::vector<int> r_ref = {at(0, 0), at(1, 0), at(1, 1), at(2, 1), at(2, 2), at(3, 2)};
  const std::vector<int> p1 = {at(0, 0), at(0, 1), at(1, 1), at(2, 1), at(3, 1), at(3, 2)};
  const std::vector<int> p2 = {at(0, 1), at(1, 1), at(2, 1), at(3, 1)};
  EXPECT_DOUBLE_EQ(cls(*g, r_ref, r_ref), 1.0);

  // The doctest calls cls(reference, prediction): here prediction = R_ref, reference = P_1.
  // Each node of P_1 is at distance 0 from R_ref except (0,1) and (3,1) (distance 1), so
  // PC = (4 + 2 e^{-1/3}) / 6. PL(P_1) = PL(R_ref) = 5, EPL = 5 PC, LS = 5PC / (5PC + 5 - 5PC) =
  // PC, CLS = PC^2.
  const double pc1 = (4.0 + 2.0 * std::exp(-1.0 / 3.0)) / 6.0;
  EXPECT_DOUBLE_EQ(cls(*g, r_ref, p1), 0.81994915125863865);
  EXPECT_NEAR(cls(*g, r_ref, p1), pc1 * pc1, 1e-15);

  // Reference P_2: (0,1) and (3,1) are at distance 1, PC = (2 + 2 e^{-1/3}) / 4, PL(P_2) = 3,
  // EPL = 3 PC, PL(prediction) = 5, LS = 3PC / (3PC + 5 - 3PC) = 3PC / 5, CLS = 3 PC^2 / 5.
  const double pc2 = (2.0 + 2.0 * std::exp(-1.0 / 3.0)) / 4.0;
  EXPECT_DOUBLE_EQ(cls(*g, r_ref, p2), 0.44197196102702557);
  EXPECT_NEAR(cls(*g, r_ref, p2), 0.6 * pc2 * pc2, 1e-15);

  // scoreEpisode(graph, reference, prediction) maps the same way.
  EXPECT_DOUBLE_EQ(scoreEpisode(*g, p2, r_ref).cls, 0.44197196102702557);
}

// ---------------------------------------------------------------------------------------------
// Goal metrics on small hand-made graphs (z = 1.5 everywhere; all lengths are exact in binary).

// A U-shaped corridor: 0 (0,0) - 1 (0,3) - 2 (4,3) - 3 (4,0), edge lengths 3, 4, 3. There is a
// wall between 0 and 3: straight-line 4 m apart, geodesically 10 m. Node 4 (1,1) is isolated.
std::unique_ptr<NavGraph> corridor() {
  return makeGraph("corridor", {{0, 0, 1.5}, {0, 3, 1.5}, {4, 3, 1.5}, {4, 0, 1.5}, {1, 1, 1.5}},
                   {{0, 1}, {1, 2}, {2, 3}});
}

// A diamond from 0 (0,0) to 2 (6,0): straight through 1 (3,0) (3 + 3 m) or round through
// 3 (3,4) (5 + 5 m).
std::unique_ptr<NavGraph> diamond() {
  return makeGraph("diamond", {{0, 0, 1.5}, {3, 0, 1.5}, {6, 0, 1.5}, {3, 4, 1.5}},
                   {{0, 1}, {1, 2}, {0, 3}, {3, 2}});
}

TEST(Metrics, GoalMetricsAreGeodesic) {
  auto g = corridor();
  ASSERT_DOUBLE_EQ(g->straightDistance(0, 3), 4.0);
  ASSERT_DOUBLE_EQ(g->distance(0, 3), 10.0);
  const std::vector<int> r = {0, 1, 2, 3};
  // P goes to 2 and back to 1: TL = 3 + 4 + 4 = 11; NE = d(1, 3) = 7 (straight line: 5);
  // OE = min(10, 7, 3, 7) = 3, not < 3, so neither success nor oracle success.
  const EpisodeMetrics m = scoreEpisode(*g, r, {0, 1, 2, 1});
  EXPECT_DOUBLE_EQ(m.trajectory_length, 11.0);
  EXPECT_DOUBLE_EQ(m.navigation_error, 7.0);
  EXPECT_DOUBLE_EQ(m.oracle_error, 3.0);
  EXPECT_EQ(m.success, 0.0);
  EXPECT_EQ(m.oracle_success, 0.0);
  EXPECT_EQ(m.spl, 0.0);
  EXPECT_EQ(m.spl_ref_length, 0.0);
  EXPECT_EQ(m.sdtw, 0.0);
  EXPECT_EQ(m.steps, 3);

  // A prediction that jumps from 0 to 3 (no edge) counts the geodesic, 10 m, not 4 m.
  EXPECT_DOUBLE_EQ(pathLength(*g, {0, 3}), 10.0);
  EXPECT_DOUBLE_EQ(scoreEpisode(*g, r, {0, 3}).trajectory_length, 10.0);
  EXPECT_DOUBLE_EQ(pathLength(*g, {2}), 0.0);
  EXPECT_DOUBLE_EQ(pathLength(*g, {2, 2, 2}), 0.0);
}

TEST(Metrics, SuccessIsStrictAtThreeMetres) {
  auto g = corridor();
  const std::vector<int> r = {0, 1, 2, 3};
  // Stopping at 2: NE = d(2, 3) = 3.0 exactly, so success = 0 (NE < 3 is required).
  const EpisodeMetrics at3 = scoreEpisode(*g, r, {0, 1, 2});
  EXPECT_EQ(at3.navigation_error, 3.0);
  EXPECT_EQ(at3.success, 0.0);
  EXPECT_EQ(at3.oracle_success, 0.0);
  EXPECT_EQ(at3.spl, 0.0);
  // With a 3.5 m threshold the same episode succeeds: TL = 7 < L* = 10, so SPL = 1.
  MetricOptions wide;
  wide.success_distance_m = 3.5;
  const EpisodeMetrics at35 = scoreEpisode(*g, r, {0, 1, 2}, wide);
  EXPECT_EQ(at35.success, 1.0);
  EXPECT_EQ(at35.oracle_success, 1.0);
  EXPECT_DOUBLE_EQ(at35.spl, 1.0);
}

TEST(Metrics, SplOfficialVersusReferenceLength) {
  auto g = diamond();
  const std::vector<int> detour = {0, 3, 2};  // L_R = 10, but L* = d(0, 2) = 6
  // Straight: TL = 6, SPL = 6 / 6 = 1, SPL_ref = 10 / max(6, 10) = 1.
  const EpisodeMetrics straight = scoreEpisode(*g, detour, {0, 1, 2});
  EXPECT_DOUBLE_EQ(straight.trajectory_length, 6.0);
  EXPECT_EQ(straight.success, 1.0);
  EXPECT_DOUBLE_EQ(straight.spl, 1.0);
  EXPECT_DOUBLE_EQ(straight.spl_ref_length, 1.0);
  // Following the reference: TL = 10, SPL = 6 / 10, SPL_ref = 10 / 10.
  const EpisodeMetrics follow = scoreEpisode(*g, detour, {0, 3, 2});
  EXPECT_DOUBLE_EQ(follow.spl, 0.6);
  EXPECT_DOUBLE_EQ(follow.spl_ref_length, 1.0);
  EXPECT_DOUBLE_EQ(follow.ndtw, 1.0);
  // Back and forth: TL = 3 + 3 + 3 + 3 = 12, SPL = 6 / 12, SPL_ref = 10 / 12.
  const EpisodeMetrics dither = scoreEpisode(*g, detour, {0, 1, 0, 1, 2});
  EXPECT_DOUBLE_EQ(dither.trajectory_length, 12.0);
  EXPECT_DOUBLE_EQ(dither.spl, 0.5);
  EXPECT_DOUBLE_EQ(dither.spl_ref_length, 10.0 / 12.0);
}

TEST(Metrics, AgentThatNeverMoves) {
  auto g = corridor();
  // P = (s): TL = 0 and NE = OE = L* = 10; steps 0.
  const EpisodeMetrics m = scoreEpisode(*g, {0, 1, 2, 3}, {0});
  EXPECT_EQ(m.trajectory_length, 0.0);
  EXPECT_DOUBLE_EQ(m.navigation_error, 10.0);
  EXPECT_DOUBLE_EQ(m.oracle_error, 10.0);
  EXPECT_EQ(m.success, 0.0);
  EXPECT_EQ(m.spl, 0.0);
  EXPECT_EQ(m.steps, 0);
  // Turning in place records the viewpoint again: still TL 0, but 2 steps.
  const EpisodeMetrics turns = scoreEpisode(*g, {0, 1, 2, 3}, {0, 0, 0});
  EXPECT_EQ(turns.trajectory_length, 0.0);
  EXPECT_EQ(turns.steps, 2);

  // A goal 3 m from the start with d_th = 3.5 m: not moving succeeds, with
  // SPL = L* / max(0, L*) = 1 and SPL_ref = L_R / max(0, L_R, 0.01) = 1.
  auto d = diamond();
  MetricOptions wide;
  wide.success_distance_m = 3.5;
  const EpisodeMetrics near = scoreEpisode(*d, {0, 1}, {0}, wide);
  EXPECT_EQ(near.success, 1.0);
  EXPECT_DOUBLE_EQ(near.spl, 1.0);
  EXPECT_DOUBLE_EQ(near.spl_ref_length, 1.0);
}

TEST(Metrics, StartEqualsGoal) {
  auto g = diamond();
  // R = P = (1): TL = L* = 0, so SPL = success = 1; SPL_ref = 1 * 0 / max(0, 0, 0.01) = 0.
  // DTW = 0, nDTW = 1; PC = 1, EPL = PL(P) = 0, so LS = 1 and CLS = 1.
  const EpisodeMetrics m = scoreEpisode(*g, {1}, {1});
  EXPECT_EQ(m.trajectory_length, 0.0);
  EXPECT_EQ(m.navigation_error, 0.0);
  EXPECT_EQ(m.success, 1.0);
  EXPECT_EQ(m.spl, 1.0);
  EXPECT_EQ(m.spl_ref_length, 0.0);
  EXPECT_EQ(m.ndtw, 1.0);
  EXPECT_EQ(m.sdtw, 1.0);
  EXPECT_EQ(m.cls, 1.0);
  expectNoNan(m);
  // Leaving and coming back: TL = 6 > L* = 0, SPL = 0 / 6 = 0, still a success.
  // DTW: the middle node 0 costs d(0, 1) = 3, nDTW = exp(-3 / 3). PL(P) = 6 > EPL = 0: LS = 0.
  const EpisodeMetrics away = scoreEpisode(*g, {1}, {1, 0, 1});
  EXPECT_DOUBLE_EQ(away.trajectory_length, 6.0);
  EXPECT_EQ(away.success, 1.0);
  EXPECT_EQ(away.spl, 0.0);
  EXPECT_DOUBLE_EQ(away.ndtw, std::exp(-1.0));
  EXPECT_EQ(away.cls, 0.0);
}

TEST(Metrics, CollapseRepeats) {
  EXPECT_EQ(collapseRepeats({7, 7, 8, 7}), (std::vector<int>{7, 8, 7}));
  EXPECT_EQ(collapseRepeats({5}), (std::vector<int>{5}));
  EXPECT_EQ(collapseRepeats({5, 5, 5}), (std::vector<int>{5}));
  EXPECT_TRUE(collapseRepeats({}).empty());

  auto g = diamond();
  const std::vector<int> r = {0, 1, 2};
  const std::vector<int> p = {0, 3, 3, 3, 2};  // the detour, turning twice at 3
  // Distances from 3: d(3,0) = d(3,2) = 5, d(3,1) = 8. Each row of the DTW table for node 3 adds
  // at least 5. Collapsed P = (0, 3, 2): D = 0 + 5 (3 matched to 0 or 2) + 3 (2 matched to 1)...
  // the best warp is (0~0, 3~0, 2~1, 2~2) or (0~0, 3~2, 2~2) etc. with cost 8, nDTW = exp(-8/9).
  // Each extra 3 costs 5 more: DTW(P) = 18, nDTW = exp(-2).
  EXPECT_DOUBLE_EQ(dtw(*g, collapseRepeats(p), r), 8.0);
  EXPECT_DOUBLE_EQ(dtw(*g, p, r), 18.0);

  MetricOptions collapse;
  collapse.collapse_repeats = true;
  const EpisodeMetrics raw = scoreEpisode(*g, r, p);
  const EpisodeMetrics col = scoreEpisode(*g, r, p, collapse);
  EXPECT_EQ(raw.steps, 4);
  EXPECT_EQ(col.steps, 2);
  EXPECT_DOUBLE_EQ(raw.ndtw, std::exp(-2.0));
  EXPECT_DOUBLE_EQ(col.ndtw, std::exp(-8.0 / 9.0));
  EXPECT_DOUBLE_EQ(raw.sdtw, raw.ndtw);
  EXPECT_DOUBLE_EQ(col.sdtw, col.ndtw);
  // TL = 5 + 0 + 0 + 5 = 10, NE = OE = 0 either way.
  for (const EpisodeMetrics& m : {raw, col}) {
    EXPECT_DOUBLE_EQ(m.trajectory_length, 10.0);
    EXPECT_EQ(m.navigation_error, 0.0);
    EXPECT_EQ(m.oracle_error, 0.0);
    EXPECT_EQ(m.success, 1.0);
    EXPECT_DOUBLE_EQ(m.spl, 0.6);
  }
  // CLS cannot change: PC = (1 + e^{-1} + 1) / 3 (node 1 is 3 m from P), PL(R) = 6, EPL = 6 PC,
  // PL(P) = 10 > EPL, LS = EPL / 10, CLS = 0.6 PC^2.
  const double pc = (2.0 + std::exp(-1.0)) / 3.0;
  EXPECT_NEAR(raw.cls, 0.6 * pc * pc, 1e-15);
  EXPECT_EQ(col.cls, raw.cls);
}

TEST(Metrics, UnreachableGoalGivesInfinityNotNan) {
  auto g = corridor();  // node 4 is isolated
  // Goal = the isolated node: NE = OE = inf, every DTW warp costs inf so nDTW = 0, PC = 0.
  const EpisodeMetrics to_isolated = scoreEpisode(*g, {4}, {0, 1});
  EXPECT_EQ(to_isolated.navigation_error, kInf);
  EXPECT_EQ(to_isolated.oracle_error, kInf);
  EXPECT_EQ(to_isolated.success, 0.0);
  EXPECT_EQ(to_isolated.oracle_success, 0.0);
  EXPECT_EQ(to_isolated.spl, 0.0);
  EXPECT_EQ(to_isolated.spl_ref_length, 0.0);
  EXPECT_EQ(to_isolated.ndtw, 0.0);
  EXPECT_EQ(to_isolated.sdtw, 0.0);
  EXPECT_EQ(to_isolated.cls, 0.0);
  EXPECT_DOUBLE_EQ(to_isolated.trajectory_length, 3.0);
  expectNoNan(to_isolated);

  // Starting on the isolated node: TL 0, NE inf.
  const EpisodeMetrics from_isolated = scoreEpisode(*g, {0, 1, 2, 3}, {4});
  EXPECT_EQ(from_isolated.trajectory_length, 0.0);
  EXPECT_EQ(from_isolated.navigation_error, kInf);
  EXPECT_EQ(from_isolated.ndtw, 0.0);
  expectNoNan(from_isolated);

  // A reference that crosses components, R = (0, 4): L* = L_R = PL(R) = inf.
  // P = (0, 1): NE = inf, nDTW = 0 (column 2 costs inf); PC = (1 + 0) / 2, EPL = inf > PL(P) = 3,
  // LS = 1/2 (the limit), CLS = 1/4.
  const EpisodeMetrics broken = scoreEpisode(*g, {0, 4}, {0, 1});
  EXPECT_EQ(broken.navigation_error, kInf);
  EXPECT_EQ(broken.success, 0.0);
  EXPECT_EQ(broken.spl, 0.0);
  EXPECT_EQ(broken.ndtw, 0.0);
  EXPECT_DOUBLE_EQ(broken.cls, 0.25);
  expectNoNan(broken);
  // P = R (a jump): TL = inf, NE = 0, success; L* = TL = inf gives SPL = 1, as does SPL_ref;
  // DTW = 0, nDTW = 1; PC = 1, EPL = PL(P) = inf, LS = 1, CLS = 1.
  const EpisodeMetrics jump = scoreEpisode(*g, {0, 4}, {0, 4});
  EXPECT_EQ(jump.trajectory_length, kInf);
  EXPECT_EQ(jump.navigation_error, 0.0);
  EXPECT_EQ(jump.success, 1.0);
  EXPECT_EQ(jump.spl, 1.0);
  EXPECT_EQ(jump.spl_ref_length, 1.0);
  EXPECT_EQ(jump.ndtw, 1.0);
  EXPECT_EQ(jump.cls, 1.0);
  // A finite prediction that ends at a reachable goal from the wrong start: L* stays infinite.
  // P = (4): TL = 0 <= L* = inf, NE = 0, SPL = 1.
  const EpisodeMetrics elsewhere = scoreEpisode(*g, {0, 4}, {4});
  EXPECT_EQ(elsewhere.success, 1.0);
  EXPECT_EQ(elsewhere.spl, 1.0);
  expectNoNan(elsewhere);
  // A prediction that jumps across components on a valid reference: TL = inf, SPL = 0, CLS = 0.
  const EpisodeMetrics teleport = scoreEpisode(*g, {0, 1, 2, 3}, {0, 4, 3});
  EXPECT_EQ(teleport.trajectory_length, kInf);
  EXPECT_EQ(teleport.success, 1.0);
  EXPECT_EQ(teleport.spl, 0.0);
  EXPECT_EQ(teleport.spl_ref_length, 0.0);
  EXPECT_EQ(teleport.cls, 0.0);
  EXPECT_EQ(teleport.ndtw, 0.0);  // node 4 costs inf in every warp
  expectNoNan(teleport);
}

TEST(MetricsDeathTest, EmptyPathsAreProgrammerErrors) {
  auto g = diamond();
  EXPECT_DEATH(scoreEpisode(*g, {}, {0}), "reference must not be empty");
  EXPECT_DEATH(scoreEpisode(*g, {0}, {}), "prediction must not be empty");
  EXPECT_DEATH(scoreEpisode(*g, {0}, {9}), "prediction holds node 9");
}

// ---------------------------------------------------------------------------------------------
// Properties on the real Matterport3D graphs.

class MetricsOnMp3d : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!navbridge::testing::haveMp3d()) return;
    graphs_ = new NavGraphSet(NavGraphSet::load(navbridge::testing::mp3dConnectivityDir()));
  }
  static void TearDownTestSuite() {
    delete graphs_;
    graphs_ = nullptr;
  }

  struct Pair {
    const NavGraph* graph;
    int start;
    int goal;
  };

  // `count` random (start, goal) pairs of included, connected, distinct nodes; seeded.
  static std::vector<Pair> randomPairs(int count, unsigned seed) {
    std::mt19937 rng(seed);
    std::vector<Pair> out;
    const auto& ids = graphs_->scanIds();
    while (static_cast<int>(out.size()) < count) {
      const NavGraph& g = graphs_->scan(ids[rng() % ids.size()]);
      const int s = static_cast<int>(rng() % static_cast<unsigned>(g.size()));
      const int t = static_cast<int>(rng() % static_cast<unsigned>(g.size()));
      if (s == t || !g.included(s) || !g.included(t) || std::isinf(g.distance(s, t))) continue;
      out.push_back({&g, s, t});
    }
    return out;
  }

  static NavGraphSet* graphs_;
};

NavGraphSet* MetricsOnMp3d::graphs_ = nullptr;

TEST_F(MetricsOnMp3d, ShortestPathScoresPerfectly) {
  NAVBRIDGE_REQUIRE_MP3D();
  for (const Pair& q : randomPairs(2000, 1234)) {
    const NavGraph& g = *q.graph;
    const std::vector<int> sp = g.shortestPath(q.start, q.goal);
    ASSERT_GE(sp.size(), 2u);
    SCOPED_TRACE(g.scanId() + " " + g.viewpointId(q.start) + " -> " + g.viewpointId(q.goal));
    const EpisodeMetrics m = scoreEpisode(g, sp, sp);
    EXPECT_EQ(m.navigation_error, 0.0);
    EXPECT_EQ(m.oracle_error, 0.0);
    EXPECT_EQ(m.success, 1.0);
    EXPECT_EQ(m.oracle_success, 1.0);
    EXPECT_NEAR(m.trajectory_length, g.distance(q.start, q.goal), 1e-9);
    EXPECT_NEAR(m.spl, 1.0, 1e-12);
    // SPL_ref's 0.01 m floor bites on the near-duplicate panoramas (edges of 0.17 mm, spec
    // §1.5): there SPL_ref = L_R / 0.01 < 1 even for a perfect agent.
    EXPECT_NEAR(m.spl_ref_length, std::min(1.0, m.trajectory_length / 0.01), 1e-12);
    EXPECT_EQ(m.ndtw, 1.0);
    EXPECT_EQ(m.sdtw, 1.0);
    EXPECT_NEAR(m.cls, 1.0, 1e-12);
    EXPECT_EQ(m.steps, static_cast<int>(sp.size()) - 1);

    // Recording turns (each viewpoint twice) changes only the step count.
    std::vector<int> with_turns;
    for (int v : sp) with_turns.insert(with_turns.end(), {v, v});
    const EpisodeMetrics t = scoreEpisode(g, sp, with_turns);
    EXPECT_EQ(t.trajectory_length, m.trajectory_length);
    EXPECT_EQ(t.spl, m.spl);
    EXPECT_EQ(t.ndtw, 1.0);
    EXPECT_EQ(t.cls, m.cls);
    EXPECT_EQ(t.steps, 2 * static_cast<int>(sp.size()) - 1);

    // An agent that never moves: TL 0, NE = OE = L*.
    const EpisodeMetrics still = scoreEpisode(g, sp, {q.start});
    EXPECT_EQ(still.trajectory_length, 0.0);
    EXPECT_EQ(still.navigation_error, g.distance(q.start, q.goal));
    EXPECT_EQ(still.oracle_error, still.navigation_error);
    EXPECT_EQ(still.spl, still.success);
    EXPECT_EQ(still.steps, 0);
    expectNoNan(still);
  }
}

// nDTW must fall strictly as the prediction drifts. Construction (monotone by proof, not by
// luck): R is a shortest path ending at g; y_1..y_K is a walk along edges away from g (d(y_i, g)
// strictly increasing) where every y_i has g as its nearest reference node: d(y_i, g) <=
// d(y_i, r_j) for all j (so no y_i lies on R). Then for the prediction R, y_1..y_k, DTW is exactly
// sum_i d(y_i, g): the warp along R at cost 0 then every y_i on g achieves it, and any warp pays
// at least min_j d(y_i, r_j) = d(y_i, g) in each y_i row. For the out-and-back prediction
// R, y_1..y_k, y_{k-1}..y_1, g the final g row can cost 0, so DTW = 2 sum_{i<k} d(y_i, g) +
// d(y_k, g). Both grow strictly with k.
TEST_F(MetricsOnMp3d, NdtwFallsStrictlyAsThePredictionDrifts) {
  NAVBRIDGE_REQUIRE_MP3D();
  int walks = 0;
  int hops_total = 0;
  for (const Pair& q : randomPairs(3000, 99)) {
    const NavGraph& g = *q.graph;
    const std::vector<int> ref = g.shortestPath(q.start, q.goal);
    const double* to_goal = g.distancesFrom(q.goal);
    auto nearestIsGoal = [&](int y) {
      const double dy = g.distance(y, q.goal);
      for (int r : ref) {
        if (g.distance(y, r) < dy) return false;
      }
      return true;
    };
    std::vector<int> walk;
    int at_node = q.goal;
    for (int k = 0; k < 6; ++k) {
      int next = -1;
      for (int v : g.neighbours(at_node)) {
        if (to_goal[v] > to_goal[at_node] && nearestIsGoal(v)) {
          next = v;
          break;
        }
      }
      if (next < 0) break;
      walk.push_back(next);
      at_node = next;
    }
    if (walk.size() < 2) continue;
    ++walks;
    hops_total += static_cast<int>(walk.size());
    SCOPED_TRACE(g.scanId() + " " + g.viewpointId(q.start) + " -> " + g.viewpointId(q.goal));

    double prev_out = ndtw(g, ref, ref);
    double prev_back = prev_out;
    double prev_spl = 1.0;
    EXPECT_EQ(prev_out, 1.0);
    double sum = 0.0;
    for (std::size_t k = 1; k <= walk.size(); ++k) {
      std::vector<int> out = ref;
      out.insert(out.end(), walk.begin(), walk.begin() + static_cast<std::ptrdiff_t>(k));
      std::vector<int> back = out;
      back.insert(back.end(), walk.rbegin() + static_cast<std::ptrdiff_t>(walk.size() - k + 1),
                  walk.rend());
      back.push_back(q.goal);
      const double dk = g.distance(walk[k - 1], q.goal);
      const double m = static_cast<double>(ref.size()) * 3.0;

      const double n_out = ndtw(g, out, ref);
      EXPECT_NEAR(dtw(g, out, ref), sum + dk, 1e-9 * (sum + dk));
      EXPECT_LT(n_out, prev_out);
      const EpisodeMetrics mb = scoreEpisode(g, ref, back);
      EXPECT_NEAR(dtw(g, back, ref), 2.0 * sum + dk, 1e-9 * (2.0 * sum + dk));
      EXPECT_NEAR(mb.ndtw, std::exp(-(2.0 * sum + dk) / m), 1e-12);
      EXPECT_LT(mb.ndtw, prev_back);
      // The out-and-back agent still succeeds, ever less efficiently.
      EXPECT_EQ(mb.success, 1.0);
      EXPECT_EQ(mb.sdtw, mb.ndtw);
      EXPECT_LT(mb.spl, prev_spl);
      prev_out = n_out;
      prev_back = mb.ndtw;
      prev_spl = mb.spl;
      sum += dk;
    }
  }
  // The construction must actually have been exercised.
  EXPECT_GT(walks, 500);
  EXPECT_GT(hops_total, 3 * walks / 2);
}

TEST_F(MetricsOnMp3d, ThreadsGiveIdenticalResults) {
  NAVBRIDGE_REQUIRE_MP3D();
  const std::vector<Pair> pairs = randomPairs(400, 7);
  std::vector<std::vector<int>> refs, preds;
  std::mt19937 rng(8);
  for (const Pair& q : pairs) {
    refs.push_back(q.graph->shortestPath(q.start, q.goal));
    // A random walk of 2..9 steps from the start, with repeats.
    std::vector<int> p{q.start};
    const int steps = 2 + static_cast<int>(rng() % 8);
    for (int k = 0; k < steps; ++k) {
      const IndexRange nb = q.graph->neighbours(p.back());
      const auto pick = static_cast<std::size_t>(rng() % (nb.size() + 1));
      p.push_back(pick == nb.size() ? p.back() : nb[pick]);
    }
    preds.push_back(std::move(p));
  }
  auto scoreRange = [&](std::size_t begin, std::size_t end, std::vector<EpisodeMetrics>* out) {
    for (std::size_t i = begin; i < end; ++i)
      (*out)[i] = scoreEpisode(*pairs[i].graph, refs[i], preds[i]);
  };
  std::vector<EpisodeMetrics> serial(pairs.size()), parallel(pairs.size());
  scoreRange(0, pairs.size(), &serial);
  std::thread a(scoreRange, 0, pairs.size() / 2, &parallel);
  std::thread b(scoreRange, pairs.size() / 2, pairs.size(), &parallel);
  a.join();
  b.join();
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(serial[i].trajectory_length, parallel[i].trajectory_length);
    EXPECT_EQ(serial[i].navigation_error, parallel[i].navigation_error);
    EXPECT_EQ(serial[i].spl, parallel[i].spl);
    EXPECT_EQ(serial[i].ndtw, parallel[i].ndtw);
    EXPECT_EQ(serial[i].cls, parallel[i].cls);
    EXPECT_EQ(serial[i].steps, parallel[i].steps);
  }
}

}  // namespace
}  // namespace navbridge::bridge
