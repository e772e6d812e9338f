// Tests of bridge/authoring/worldgen/instruction_writer.cpp and episode_sampler.cpp on hand-made
// worlds: left/right from the direction of travel (heading 0 = +y, clockwise positive), turns from
// the start heading, rooms left and entered, the object nearest the goal, empty instructions for
// worlds without objects, and the R2R/RxR sampling rules.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "bridge/authoring/worldgen/episode_sampler.h"
#include "bridge/authoring/worldgen/instruction_writer.h"
#include "bridge/graph/episodes.h"
#include "sim/core/angles.h"
#include "sim/core/rng.h"
#include "tests/common/graph_fixtures.h"

namespace navbridge::bridge::worldgen {
namespace {

using ::testing::AnyOf;
using ::testing::HasSubstr;
using ::testing::Not;

SceneObjectInfo object(int id, const std::string& label, const std::string& colour,
                       const std::string& room, double x, double y) {
  SceneObjectInfo o;
  o.id = id;
  o.label = label;
  o.colour = colour;
  o.room = room;
  o.center = Eigen::Vector3d(x, y, 0.4);
  o.size = Eigen::Vector3d(0.5, 0.5, 0.8);
  return o;
}

RoomInfo room(const std::string& id, const std::string& type, double y0, double y1) {
  RoomInfo r;
  r.id = id;
  r.type = type;
  r.box = Eigen::AlignedBox2d(Eigen::Vector2d(-3, y0), Eigen::Vector2d(3, y1));
  return r;
}

bool startsWithAny(const std::string& text, const std::vector<std::string>& prefixes) {
  for (const auto& p : prefixes) {
    if (text.rfind(p, 0) == 0) return true;
  }
  return false;
}

// Nodes 0..2 on a line along +y, 2 m apart, camera 1.5 m above a floor at z = 0.
class StraightLine : public ::testing::Test {
 protected:
  StraightLine()
      : graph_("line",
               navbridge::testing::makeRecords({{0, 0, 1.5}, {0, 2, 1.5}, {0, 4, 1.5}},
                                               {{0, 1}, {1, 2}}),
               "line") {
    rooms_ = {room("r0", "bedroom", -1, 6)};
    objects_ = {object(0, "sofa", "blue", "r0", 1.0, 2.9),      // right of +y travel
                object(1, "chair", "red", "r0", -1.0, 3.0),     // left of +y travel
                object(2, "fridge", "white", "r0", 0.5, 5.0)};  // nearest the goal
  }
  NavGraph graph_;
  std::vector<RoomInfo> rooms_;
  std::vector<SceneObjectInfo> objects_;
};

TEST_F(StraightLine, LandmarksAreOnTheSideOfTravel) {
  const InstructionWriter writer(graph_, rooms_, objects_);
  Rng rng(1);
  const Instruction forward = writer.write({0, 1, 2}, 0.0, InstructionStyle::kNarrative, rng);
  EXPECT_THAT(forward.text, HasSubstr("the blue sofa on your right"));
  EXPECT_THAT(forward.text, HasSubstr("the red chair on your left"));
  EXPECT_THAT(forward.text, HasSubstr("the white fridge"));
  EXPECT_EQ(forward.object_ids, (std::vector<int>{0, 1, 2}));
  // Walking back the other way (heading pi, facing -y) swaps the sides; a plant marks the goal.
  objects_.push_back(object(3, "plant", "green", "r0", 0.3, -1.0));
  const InstructionWriter back(graph_, rooms_, objects_);
  const Instruction reverse = back.write({2, 1, 0}, kPi, InstructionStyle::kNarrative, rng);
  EXPECT_THAT(reverse.text, HasSubstr("the red chair on your right"));
  EXPECT_THAT(reverse.text, HasSubstr("the blue sofa on your left"));
  EXPECT_THAT(reverse.text, HasSubstr("the green plant"));
}

TEST_F(StraightLine, FirstTurnIsFromTheStartHeading) {
  const InstructionWriter writer(graph_, rooms_, objects_);
  for (int k = 0; k < 10; ++k) {
    Rng rng(static_cast<std::uint64_t>(k));
    const std::string ahead = writer.write({0, 1, 2}, 0.0, InstructionStyle::kStepByStep, rng).text;
    EXPECT_THAT(ahead, AnyOf(HasSubstr("Walk forward"), HasSubstr("Go straight ahead"),
                             HasSubstr("Move ahead")))
        << ahead;
    // Facing -y, the path (+y) is behind.
    const std::string behind =
        writer.write({0, 1, 2}, kPi, InstructionStyle::kStepByStep, rng).text;
    EXPECT_THAT(behind, AnyOf(HasSubstr("Turn around"), HasSubstr("Turn back"))) << behind;
    // Facing +x (heading pi/2), +y is to the left; facing -x, to the right.
    const std::string left =
        writer.write({0, 1, 2}, kPi / 2.0, InstructionStyle::kStepByStep, rng).text;
    EXPECT_TRUE(startsWithAny(left, {"Turn left", "Make a left", "Take a left turn"})) << left;
    const std::string right =
        writer.write({0, 1, 2}, 3.0 * kPi / 2.0, InstructionStyle::kStepByStep, rng).text;
    EXPECT_TRUE(startsWithAny(right, {"Turn right", "Make a right", "Take a right turn"})) << right;
  }
}

TEST_F(StraightLine, RoomsLeftAndEnteredAreNamed) {
  rooms_ = {room("r0", "bedroom", -1, 2.5), room("r1", "kitchen", 2.5, 6)};
  objects_[1].room = "r1";
  objects_[2].room = "r1";
  const InstructionWriter writer(graph_, rooms_, objects_);
  EXPECT_EQ(writer.roomOf(0), 0);
  EXPECT_EQ(writer.roomOf(2), 1);
  Rng rng(3);
  const std::string rooms = writer.write({0, 1, 2}, 0.0, InstructionStyle::kRooms, rng).text;
  EXPECT_THAT(rooms, AnyOf(HasSubstr("Leave the bedroom"), HasSubstr("Exit the bedroom"),
                           HasSubstr("Walk out of the bedroom")))
      << rooms;
  EXPECT_THAT(rooms, HasSubstr("the kitchen")) << rooms;
  EXPECT_THAT(rooms, HasSubstr("the white fridge")) << rooms;
}

TEST_F(StraightLine, ThreeInstructionsDiffer) {
  const InstructionWriter writer(graph_, rooms_, objects_);
  for (std::uint64_t k = 0; k < 20; ++k) {
    Rng rng(k);
    const auto set = writer.writeSet({0, 1, 2}, 0.0, 3, false, rng);
    ASSERT_EQ(set.size(), 3u);
    EXPECT_NE(set[0].text, set[1].text);
    EXPECT_NE(set[0].text, set[2].text);
    EXPECT_NE(set[1].text, set[2].text);
  }
}

TEST_F(StraightLine, NoObjectsMeansEmptyInstructions) {
  const std::vector<SceneObjectInfo> none;
  const InstructionWriter writer(graph_, rooms_, none);
  EXPECT_FALSE(writer.canDescribe());
  Rng rng(1);
  EXPECT_EQ(writer.write({0, 1, 2}, 0.0, InstructionStyle::kStepByStep, rng).text, "");
}

// Bare turns (no landmark, no room, no stairs): node 0 at the origin, node 1 2 m ahead (+y);
// from node 1, node 2 lies 129 deg right of +y; from node 2, node 3 another 150 deg right; from
// node 1, node 4 lies 90 deg left. The one object is far from every leg and from the goals.
class BareTurns : public ::testing::Test {
 protected:
  BareTurns()
      : graph_("bare",
               navbridge::testing::makeRecords(positions(), {{0, 1}, {1, 2}, {2, 3}, {1, 4}}),
               "bare") {
    rooms_ = {room("r0", "hallway", -1, 6)};
    objects_ = {object(0, "plant", "green", "r0", 2.5, 5.5)};
  }
  static std::vector<Eigen::Vector3d> positions() {
    auto step = [](const Eigen::Vector3d& from, double heading_deg) {
      const double h = heading_deg * kPi / 180.0;
      return Eigen::Vector3d(from.x() + 2.0 * std::sin(h), from.y() + 2.0 * std::cos(h), 1.5);
    };
    const Eigen::Vector3d n0(0, 0, 1.5);
    const Eigen::Vector3d n1 = step(n0, 0.0);
    const Eigen::Vector3d n2 = step(n1, 129.0);
    const Eigen::Vector3d n3 = step(n2, 279.0);
    return {n0, n1, n2, n3, step(n1, -90.0)};
  }
  NavGraph graph_;
  std::vector<RoomInfo> rooms_;
  std::vector<SceneObjectInfo> objects_;
};

TEST_F(BareTurns, AStraightFirstMoveIsSaidBeforeTheNextTurn) {
  const InstructionWriter writer(graph_, rooms_, objects_);
  for (std::uint64_t k = 0; k < 10; ++k) {
    Rng rng(k);
    const std::string text = writer.write({0, 1, 4}, 0.0, InstructionStyle::kStepByStep, rng).text;
    EXPECT_TRUE(startsWithAny(text, {"Walk forward", "Go straight ahead", "Move ahead"})) << text;
    EXPECT_THAT(text, HasSubstr("left")) << text;
  }
}

TEST_F(BareTurns, TurnsThatAddUpToHalfATurnKeepTheirSide) {
  const InstructionWriter writer(graph_, rooms_, objects_);
  for (std::uint64_t k = 0; k < 10; ++k) {
    Rng rng(k);
    const std::string text =
        writer.write({0, 1, 2, 3}, 0.0, InstructionStyle::kStepByStep, rng).text;
    EXPECT_THAT(text, HasSubstr("right")) << text;
    EXPECT_THAT(text, Not(HasSubstr("left"))) << text;
  }
}

// The words for a move follow MARVAL's 30-degree relative-direction bins (edges at 15, 45, 135
// degrees), so no bin holds two kinds of move. A path of 2 m edges from heading 0 whose moves
// turn by `turns` degrees (the first from the start heading), in a room with one far object.
std::string describe(const std::vector<double>& turns) {
  std::vector<Eigen::Vector3d> p = {{0, 0, 1.5}};
  std::vector<std::pair<int, int>> edges;
  double h = 0.0;
  for (const double t : turns) {
    h += t * kPi / 180.0;
    p.emplace_back(p.back().x() + 2.0 * std::sin(h), p.back().y() + 2.0 * std::cos(h), 1.5);
    edges.emplace_back(static_cast<int>(p.size()) - 2, static_cast<int>(p.size()) - 1);
  }
  const NavGraph graph("bins", navbridge::testing::makeRecords(p, edges), "bins");
  const std::vector<RoomInfo> rooms = {room("r0", "hallway", -9, 9)};
  const std::vector<SceneObjectInfo> objects = {object(0, "plant", "green", "r0", 8.9, -8.9)};
  const InstructionWriter writer(graph, rooms, objects);
  std::vector<int> path(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) path[i] = static_cast<int>(i);
  Rng rng(3);
  return writer.write(path, 0.0, InstructionStyle::kStepByStep, rng).text;
}

TEST(TurnWords, FollowTheRelativeDirectionBins) {
  const std::vector<std::string> straight = {"Walk forward", "Go straight ahead", "Move ahead"};
  const std::vector<std::string> bear = {"Bear", "Veer", "Turn slightly"};
  const std::vector<std::string> turn = {"Turn left", "Turn right", "Make a", "Take a"};
  const std::vector<std::string> around = {"Turn around", "Turn back"};
  const std::vector<std::pair<double, std::vector<std::string>>> cases = {
      {0.0, straight}, {14.0, straight}, {16.0, bear},    {44.0, bear},   {46.0, turn},
      {90.0, turn},    {134.0, turn},    {136.0, around}, {179.0, around}};
  for (const auto& [deg, words] : cases) {
    for (const double sign : {1.0, -1.0}) {
      const std::string text = describe({sign * deg});
      EXPECT_TRUE(startsWithAny(text, words)) << sign * deg << " deg: " << text;
      if (words != straight && words != around) {
        EXPECT_THAT(text, HasSubstr(sign > 0 ? "right" : "left")) << text;
      }
    }
  }
}

TEST(TurnWords, AMoveTurningLessThan45DegreesCarriesOnItsLeg) {
  for (const double deg : {-40.0, 40.0}) {
    const std::string text = describe({0.0, 0.0, deg});
    EXPECT_THAT(text, Not(AnyOf(HasSubstr("left"), HasSubstr("right")))) << text;
  }
  for (const double deg : {-50.0, 50.0}) {
    EXPECT_THAT(describe({0.0, 0.0, deg}), HasSubstr(deg > 0 ? "right" : "left"));
  }
}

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

TEST(Rng, IsDeterministicAndInRange) {
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next(), b.next());
  Rng r(7);
  std::vector<int> counts(5, 0);
  for (int i = 0; i < 5000; ++i) {
    const auto v = r.uniformInt(-2, 2);
    ASSERT_GE(v, -2);
    ASSERT_LE(v, 2);
    ++counts[static_cast<std::size_t>(v + 2)];
    const double u = r.uniform(1.0, 3.0);
    ASSERT_GE(u, 1.0);
    ASSERT_LT(u, 3.0);
  }
  for (int c : counts) EXPECT_GT(c, 800);
  // Streams are independent of draws made on the parent.
  Rng p(9);
  const Rng f1 = p.fork(3);
  p.next();
  Rng f2 = p.fork(3);
  Rng f1c = f1;
  EXPECT_EQ(f1c.next(), f2.next());
  const std::string id = r.hex32();
  EXPECT_EQ(id.size(), 32u);
  EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos);
  // mt19937_64's output sequence is fixed by the standard and every derived draw is our own
  // arithmetic, so these values hold on every platform (bit-identical worlds depend on it).
  Rng fixed(0);
  EXPECT_EQ(fixed.next(), 16461397835623557320ULL);
  EXPECT_EQ(fixed.uniformInt(0, 999999), 18946);
  EXPECT_EQ(fixed.uniform01(), 0x1.8c71331052d1cp-1);
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
