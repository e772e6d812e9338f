// Sampling episodes on a navigation graph (bridge/authoring/worldgen/episode_sampler.h): the
// R2R and RxR rules, determinism, a graph with too few paths, excluded nodes, and the JSON
// writers.

#include "bridge/authoring/worldgen/episode_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "bridge/graph/episodes.h"
#include "sim/core/angles.h"
#include "tests/common/graph_fixtures.h"

namespace navbridge::bridge::worldgen {
namespace {

// A 6 x 6 grid, 2 m apart, 4-connected: R2R paths of 4-7 edges and 5-20 m exist.
class Grid : public ::testing::Test {
 protected:
  Grid() : graph_("grid", records(), "grid") {}
  static std::vector<ViewpointRecord> records() {
    std::vector<Eigen::Vector3d> p;
    std::vector<std::pair<int, int>> e;
    for (int y = 0; y < 6; ++y) {
      for (int x = 0; x < 6; ++x) {
        p.emplace_back(2.0 * x, 2.0 * y, 1.5);
        const int i = y * 6 + x;
        if (x > 0) e.emplace_back(i - 1, i);
        if (y > 0) e.emplace_back(i - 6, i);
      }
    }
    return navbridge::testing::makeRecords(p, e);
  }
  NavGraph graph_;
};

double pathLength(const NavGraph& g, const std::vector<int>& nodes) {
  double len = 0.0;
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k)
    len += g.straightDistance(nodes[k], nodes[k + 1]);
  return len;
}

TEST_F(Grid, R2rSamplesAreShortestPathsInRange) {
  SamplerConfig c;
  c.style = EpisodeStyle::kR2r;
  c.count = 50;
  c.first_path_id = 700;
  const auto eps = sampleEpisodes(graph_, {}, {}, c, 11);
  ASSERT_EQ(eps.size(), 50u);
  std::set<std::vector<int>> paths;
  for (std::size_t k = 0; k < eps.size(); ++k) {
    const SampledEpisode& e = eps[k];
    EXPECT_EQ(e.path_id, 700 + static_cast<std::int64_t>(k));
    const int edges = static_cast<int>(e.nodes.size()) - 1;
    EXPECT_GE(edges, 4);
    EXPECT_LE(edges, 7);
    for (std::size_t i = 0; i + 1 < e.nodes.size(); ++i) {
      EXPECT_TRUE(graph_.adjacent(e.nodes[i], e.nodes[i + 1]));
    }
    EXPECT_NEAR(pathLength(graph_, e.nodes), graph_.distance(e.nodes.front(), e.nodes.back()),
                1e-9);
    EXPECT_GE(e.length_m, 5.0);
    EXPECT_LE(e.length_m, 20.0);
    EXPECT_GE(e.heading_rad, 0.0);
    EXPECT_LT(e.heading_rad, kTwoPi);
    EXPECT_NEAR(e.heading_rad * 1000.0, std::round(e.heading_rad * 1000.0), 1e-6);
    ASSERT_EQ(e.instructions.size(), 3u);
    for (const auto& ins : e.instructions) EXPECT_EQ(ins.text, "");  // no objects
    EXPECT_TRUE(paths.insert(e.nodes).second) << "a path was sampled twice";
  }
  // The same seed gives the same episodes.
  const auto again = sampleEpisodes(graph_, {}, {}, c, 11);
  ASSERT_EQ(again.size(), eps.size());
  for (std::size_t k = 0; k < eps.size(); ++k) {
    EXPECT_EQ(again[k].nodes, eps[k].nodes);
    EXPECT_EQ(again[k].heading_rad, eps[k].heading_rad);
  }
}

TEST_F(Grid, RxrSamplesVisitThreeNodesInShortestOrder) {
  SamplerConfig c;
  c.style = EpisodeStyle::kRxr;
  c.count = 40;
  c.rxr_max_steps = 12;
  c.rxr_max_m = 24.0;
  const auto eps = sampleEpisodes(graph_, {}, {}, c, 5);
  ASSERT_EQ(eps.size(), 40u);
  for (const SampledEpisode& e : eps) {
    EXPECT_LE(static_cast<int>(e.nodes.size()) - 1, 12);
    EXPECT_LE(e.length_m, 24.0 + 1e-9);
    for (std::size_t i = 0; i + 1 < e.nodes.size(); ++i) {
      EXPECT_TRUE(graph_.adjacent(e.nodes[i], e.nodes[i + 1]));
    }
    // Two shortest paths joined at a middle waypoint.
    bool split = false;
    for (std::size_t m = 1; m + 1 < e.nodes.size() && !split; ++m) {
      const std::vector<int> a(e.nodes.begin(), e.nodes.begin() + static_cast<long>(m) + 1);
      const std::vector<int> b(e.nodes.begin() + static_cast<long>(m), e.nodes.end());
      split = std::abs(pathLength(graph_, a) - graph_.distance(a.front(), a.back())) < 1e-9 &&
              std::abs(pathLength(graph_, b) - graph_.distance(b.front(), b.back())) < 1e-9;
    }
    EXPECT_TRUE(split);
    ASSERT_EQ(e.instructions.size(), 1u);
  }
}

TEST_F(Grid, JsonWritersGiveLoadableEpisodeFiles) {
  SamplerConfig c;
  c.count = 5;
  auto r2r = sampleEpisodes(graph_, {}, {}, c, 2);
  const std::vector<Episode> r2r_eps = parseEpisodes(r2rJsonText(r2r, graph_), "r2r.json");
  ASSERT_EQ(r2r_eps.size(), 15u);  // three instructions a path
  EXPECT_EQ(r2r_eps[0].instr_id, "0_0");
  EXPECT_EQ(r2r_eps[0].scan, "grid");
  EXPECT_DOUBLE_EQ(*r2r_eps[0].distance_m, std::round(r2r[0].length_m * 100.0) / 100.0);
  c.style = EpisodeStyle::kRxr;
  c.first_path_id = 40;
  auto rxr = sampleEpisodes(graph_, {}, {}, c, 2);
  for (auto& e : rxr) e.split = "val_unseen";
  const std::vector<Episode> rxr_eps = parseEpisodes(rxrJsonText(rxr, graph_), "rxr.json");
  ASSERT_EQ(rxr_eps.size(), 5u);
  EXPECT_EQ(rxr_eps[0].instr_id, "40");
  EXPECT_EQ(rxr_eps[0].language, "en-US");
  EXPECT_EQ(rxr_eps[0].split, "val_unseen");
  EXPECT_EQ(rxr_eps[0].heading_rad, rxr[0].heading_rad);
}

TEST_F(Grid, WithObjectsEveryInstructionIsWritten) {
  RoomInfo r;
  r.id = "r0";
  r.type = "kitchen";
  r.box = Eigen::AlignedBox2d(Eigen::Vector2d(-1, -1), Eigen::Vector2d(11, 11));
  std::vector<SceneObjectInfo> objects;
  for (int k = 0; k < 6; ++k) {
    SceneObjectInfo o;
    o.id = k;
    o.label = k % 2 ? "chair" : "table";
    o.colour = k % 3 ? "red" : "blue";
    o.room = "r0";
    o.center = Eigen::Vector3d(1.0 + 2.0 * k, 1.0 + 1.5 * k, 0.4);
    o.size = Eigen::Vector3d(0.5, 0.5, 0.8);
    objects.push_back(o);
  }
  SamplerConfig c;
  c.count = 6;
  for (const auto& e : sampleEpisodes(graph_, {r}, objects, c, 4)) {
    ASSERT_EQ(e.instructions.size(), 3u);
    std::set<std::string> texts;
    for (const auto& ins : e.instructions) {
      EXPECT_FALSE(ins.text.empty());
      texts.insert(ins.text);
    }
    EXPECT_EQ(texts.size(), 3u) << "the three instructions of a path differ";
  }
  // The wording comes from (seed, path id), the paths from the seed: other objects, same paths.
  const auto bare = sampleEpisodes(graph_, {}, {}, c, 4);
  const auto named = sampleEpisodes(graph_, {r}, objects, c, 4);
  ASSERT_EQ(bare.size(), named.size());
  for (std::size_t k = 0; k < bare.size(); ++k) EXPECT_EQ(bare[k].nodes, named[k].nodes);
}

TEST(EpisodeSampler, AGraphWithTooFewPathsGivesWhatItHas) {
  // Six nodes on a line 2 m apart: R2R paths of 4-7 edges and 5-20 m are 0-4, 1-5 and 0-5, in
  // either direction.
  std::vector<Eigen::Vector3d> p;
  std::vector<std::pair<int, int>> e;
  for (int i = 0; i < 6; ++i) {
    p.emplace_back(0.0, 2.0 * i, 1.5);
    if (i > 0) e.emplace_back(i - 1, i);
  }
  const NavGraph line("line", navbridge::testing::makeRecords(p, e), "line");
  SamplerConfig c;
  c.count = 20;
  const auto eps = sampleEpisodes(line, {}, {}, c, 3);
  ASSERT_EQ(eps.size(), 6u);
  std::set<std::pair<int, int>> ends;
  for (const auto& ep : eps) ends.insert({ep.nodes.front(), ep.nodes.back()});
  EXPECT_EQ(ends, (std::set<std::pair<int, int>>{{0, 4}, {4, 0}, {1, 5}, {5, 1}, {0, 5}, {5, 0}}));
  // Ids stay consecutive.
  for (std::size_t k = 0; k < eps.size(); ++k) EXPECT_EQ(eps[k].path_id, static_cast<int>(k));
}

TEST(EpisodeSampler, ExcludedNodesAreNeverUsed) {
  std::vector<Eigen::Vector3d> p;
  std::vector<std::pair<int, int>> e;
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 5; ++x) {
      p.emplace_back(2.0 * x, 2.0 * y, 1.5);
      const int i = y * 5 + x;
      if (x > 0) e.emplace_back(i - 1, i);
      if (y > 0) e.emplace_back(i - 5, i);
    }
  }
  const std::vector<int> excluded = {6, 12, 18};
  const NavGraph g("holes", navbridge::testing::makeRecords(p, e, excluded), "holes");
  for (EpisodeStyle style : {EpisodeStyle::kR2r, EpisodeStyle::kRxr}) {
    SamplerConfig c;
    c.style = style;
    c.count = 30;
    const auto eps = sampleEpisodes(g, {}, {}, c, 8);
    EXPECT_FALSE(eps.empty());
    for (const auto& ep : eps) {
      for (int n : ep.nodes) {
        EXPECT_TRUE(g.included(n)) << "node " << n;
      }
    }
  }
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
