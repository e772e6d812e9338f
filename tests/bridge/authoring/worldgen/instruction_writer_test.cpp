// Tests of bridge/authoring/worldgen/instruction_writer.cpp on hand-made worlds: left/right from
// the direction of travel (heading 0 = +y, clockwise positive), turns from the start heading,
// rooms left and entered, the object nearest the goal, and empty instructions for worlds without
// objects. (The sampling rules are tested in episode_sampler_test.cpp.)

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "bridge/authoring/worldgen/instruction_writer.h"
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

}  // namespace
}  // namespace navbridge::bridge::worldgen
