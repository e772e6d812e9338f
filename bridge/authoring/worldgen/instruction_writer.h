#pragma once

// Templated navigation instructions grounded in what a path passes.
//
// A path (node indices of a NavGraph) is cut into legs at turns of 45 degrees or more and where
// it starts or stops climbing stairs. The writer finds, from the world's rooms and objects: the
// rooms the path starts in, leaves, enters and ends in; per level leg the most salient objects
// beside it (centre 0.3-2 m to the side of the leg's line, between the leg's ends, in a room the
// leg touches) and on which side (left/right of the direction of travel, with navbridge's
// heading convention: heading 0 = +y, clockwise positive, so the right of (dx, dy) is (dy, -dx));
// the turns (from the start heading for the first leg); stairs up or down; and the objects
// nearest the start and the goal (centre within 2.5 m of the camera, those in the node's room
// first). Templates with random wording turn that into text ("Leave the bedroom, walk past the
// blue sofa on your left, and stop by the white fridge in the kitchen."). Objects are always
// named "the <colour> <label>", and every object named is within 2.5 m of a camera centre of
// the path.
//
// Rooms: a node is in the room whose box contains its floor point and whose floor is the highest
// at most 0.3 m above that point. Objects are on the storey of their room, or else of their base.
//
// The writer keeps references to the graph, rooms and objects; they must outlive it. const
// methods may be called concurrently with different generators.

#include <string>
#include <vector>

#include "bridge/graph/nav_graph.h"
#include "bridge/world/world.h"
#include "sim/core/rng.h"

namespace navbridge::bridge::worldgen {

/// One instruction and the ids of the objects it names (in order of mention, no repeats).
struct Instruction {
  std::string text;
  std::vector<int> object_ids;
};

enum class InstructionStyle {
  kStepByStep,  ///< turn by turn, one landmark a leg ("Turn left and walk past ...").
  kRooms,       ///< room to room ("Leave the bedroom and go through the hallway ...").
  kLandmarks,   ///< the landmarks in passing ("Make your way past ... to the kitchen, ...").
  kNarrative,   ///< long, RxR-like: start surroundings, every leg, up to two landmarks a leg.
};

class InstructionWriter {
 public:
  InstructionWriter(const NavGraph& graph, const std::vector<RoomInfo>& rooms,
                    const std::vector<SceneObjectInfo>& objects);

  /// false when the world has no objects: the sampler then writes empty instructions.
  bool canDescribe() const { return !objects_.empty(); }
  /// Index into the rooms of the room node `ix` stands in, or -1.
  int roomOf(int ix) const { return node_room_[static_cast<std::size_t>(ix)]; }

  /// Describes `path` (at least two nodes, consecutive nodes adjacent) started at `heading_rad`.
  Instruction write(const std::vector<int>& path, double heading_rad, InstructionStyle style,
                    Rng& rng) const;

  /// `count` (1..3) instructions of the path in the styles kStepByStep, kRooms, kLandmarks (or
  /// kNarrative alone when count is 1 and `narrative`), pairwise different.
  std::vector<Instruction> writeSet(const std::vector<int>& path, double heading_rad, int count,
                                    bool narrative, Rng& rng) const;

 private:
  struct Summary;  // what the path passes (instruction_writer.cpp)

  Summary summarise(const std::vector<int>& path, double heading_rad) const;
  bool sameStorey(int object, int node) const;
  int nearestObject(int node, double max_m) const;

  const NavGraph& graph_;
  const std::vector<RoomInfo>& rooms_;
  const std::vector<SceneObjectInfo>& objects_;
  std::vector<int> node_room_;
  std::vector<int> object_room_;      // index into rooms_, or -1
  std::vector<double> object_floor_;  // height of the floor the object stands on, m
};

}  // namespace navbridge::bridge::worldgen
