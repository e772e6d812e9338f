#include "bridge/authoring/worldgen/instruction_writer.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "sim/core/angles.h"
#include "sim/core/error.h"

namespace navbridge::bridge::worldgen {

struct InstructionWriter::Summary {
  struct Landmark {
    int object = -1;
    int side = 0;  // +1 right, -1 left
  };
  struct Leg {
    double turn_rad = 0.0;  // before the leg; the first from the start heading
    int vertical = 0;       // +1 up the stairs, -1 down
    std::vector<int> rooms_entered;
    std::vector<Landmark> landmarks;  // best first
  };
  // A room change: the room entered and whether stairs (+1 up, -1 down, 0 none) led to it.
  struct RoomStep {
    int room = -1;
    int stairs = 0;
  };
  std::vector<Leg> legs;
  std::vector<RoomStep> rooms;  // the start room (stairs 0), then every room entered
  int start_room = -1;
  int goal_room = -1;
  int start_object = -1;
  int goal_object = -1;
  int stairs = 0;  // the first stairs direction on the path, 0 for none
};

namespace {

// Turn angles are cut where MARVAL's relative-direction bins are (agent/directions.h: 30-degree
// bins centred on 0, 30, ..., 180 degrees, so edges at 15 + 30 k), so that the words for a move
// are a function of its bin: straight on below 15 degrees (bin 0), bear 15-45 (bin 30), turn
// 45-135 (bins 60, 90, 120), turn around from 135 (bins 150, 180). A move turning less than 45
// degrees carries on its leg. (Cut at 30, 60 and 150 degrees, and legs at 35, the words split
// bins 30, 60 and 150 in two, and no view's direction embedding could tell them apart.)
constexpr double kStraightDeg = 15.0;
constexpr double kBearDeg = 45.0;
constexpr double kTurnAroundDeg = 135.0;
constexpr double kLegTurnRad = kBearDeg * kPi / 180.0;
constexpr double kLandmarkMaxM = 2.0;
constexpr double kLandmarkMinM = 0.3;
constexpr double kNearObjectM = 2.5;
constexpr double kStairsDzM = 0.3;

double salience(const std::string& label) {
  static const std::map<std::string, double> kSalience = {
      {"bed", 3.0},        {"sofa", 3.0},     {"fridge", 3.0},       {"dining table", 3.0},
      {"wardrobe", 2.5},   {"bathtub", 2.5},  {"bookshelf", 2.5},    {"counter", 2.0},
      {"desk", 2.0},       {"tv", 2.0},       {"armchair", 2.0},     {"table", 2.0},
      {"stove", 2.0},      {"toilet", 2.0},   {"coffee table", 2.0}, {"cabinet", 1.5},
      {"shelf", 1.5},      {"sink", 1.5},     {"plant", 1.5},        {"bench", 1.5},
      {"lamp", 1.2},       {"tv stand", 1.0}, {"chair", 1.0},        {"office chair", 1.0},
      {"nightstand", 1.0}, {"bin", 0.5}};
  const auto it = kSalience.find(label);
  return it == kSalience.end() ? 1.0 : it->second;
}

std::string replaceAll(std::string text, const std::string& key, const std::string& value) {
  const std::string pat = "{" + key + "}";
  for (std::size_t at = text.find(pat); at != std::string::npos; at = text.find(pat, at)) {
    text.replace(at, pat.size(), value);
    at += value.size();
  }
  return text;
}

std::string capitalised(std::string s) {
  if (!s.empty() && s[0] >= 'a' && s[0] <= 'z') s[0] = static_cast<char>(s[0] - 'a' + 'A');
  return s;
}

// Builds one instruction: picks wordings and records the objects it names.
class Composer {
 public:
  Composer(const std::vector<RoomInfo>& rooms, const std::vector<SceneObjectInfo>& objects,
           Rng& rng)
      : rooms_(rooms), objects_(objects), rng_(rng) {}

  // A wording not used yet in this instruction when there is one.
  std::string pick(const std::vector<const char*>& options) {
    std::vector<const char*> fresh;
    for (const char* o : options) {
      if (std::find(used_.begin(), used_.end(), o) == used_.end()) fresh.push_back(o);
    }
    const char* chosen = rng_.pick(fresh.empty() ? options : fresh);
    used_.push_back(chosen);
    return chosen;
  }

  std::string object(int ix) {
    const SceneObjectInfo& o = objects_[static_cast<std::size_t>(ix)];
    if (std::find(named_.begin(), named_.end(), o.id) == named_.end()) named_.push_back(o.id);
    return "the " + (o.colour.empty() ? std::string() : o.colour + " ") + o.label;
  }

  std::string room(int ix) const {
    std::string t = rooms_[static_cast<std::size_t>(ix)].type;
    std::replace(t.begin(), t.end(), '_', ' ');
    return "the " + t;
  }

  // Room `ix` entered from room `from`: "another office" after an office.
  std::string roomAfter(int ix, int from) const {
    const std::string r = room(ix);
    if (from >= 0 && from != ix &&
        rooms_[static_cast<std::size_t>(from)].type == rooms_[static_cast<std::size_t>(ix)].type) {
      return "another" + r.substr(3);
    }
    return r;
  }

  std::string side(int s) const { return s > 0 ? "right" : "left"; }

  // A turn as a lower-case clause; empty for (nearly) straight on.
  std::string turn(double rad) {
    const double deg = std::abs(rad) * 180.0 / kPi;
    const std::string d = rad > 0 ? "right" : "left";
    if (deg < kStraightDeg) return "";
    if (deg < kBearDeg) {
      return replaceAll(pick({"bear {d}", "veer {d}", "turn slightly {d}"}), "d", d);
    }
    if (deg < kTurnAroundDeg) {
      return replaceAll(pick({"turn {d}", "make a {d}", "take a {d} turn"}), "d", d);
    }
    return pick({"turn around", "turn back"});
  }

  std::string stairs(int vertical) {
    return vertical > 0
               ? pick({"go up the stairs", "climb the stairs", "walk up the staircase"})
               : pick({"go down the stairs", "walk down the staircase", "head down the stairs"});
  }

  std::string pass(int object, int s) {
    return replaceAll(replaceAll(pick({"walk past {o} on your {s}", "pass {o} on your {s}",
                                       "go past {o} on your {s}", "continue with {o} on your {s}"}),
                                 "o", this->object(object)),
                      "s", side(s));
  }

  std::string enter(int room, int from) {
    return replaceAll(pick({"enter {r}", "go into {r}", "walk into {r}", "continue into {r}"}), "r",
                      roomAfter(room, from));
  }

  std::string leave(int room) {
    return replaceAll(pick({"leave {r}", "exit {r}", "walk out of {r}"}), "r", this->room(room));
  }

  // The closing sentence (capitalised, with a full stop).
  std::string stop(int goal_object, int goal_room, bool narrative) {
    std::string s;
    if (goal_object >= 0) {
      const bool with_room = goal_room >= 0 && rng_.chance(0.6);
      if (narrative) {
        s = pick({"Your goal is {o}{in}; stop right next to it.",
                  "You have arrived once you are next to {o}{in}.",
                  "Finish your walk beside {o}{in}."});
      } else {
        s = pick({"Stop by {o}{in}.", "Wait next to {o}{in}.", "Stop in front of {o}{in}.",
                  "Stop when you reach {o}{in}.", "Stop beside {o}{in}."});
      }
      s = replaceAll(s, "o", object(goal_object));
      s = replaceAll(s, "in", with_room ? " in " + room(goal_room) : "");
      return s;
    }
    if (goal_room >= 0) {
      return replaceAll(pick({"Stop in {r}.", "Wait once you are inside {r}.", "Stop inside {r}."}),
                        "r", room(goal_room));
    }
    return pick({"Stop there.", "Wait there.", "That is your goal; stop there."});
  }

  std::vector<int> named() const { return named_; }

 private:
  const std::vector<RoomInfo>& rooms_;
  const std::vector<SceneObjectInfo>& objects_;
  Rng& rng_;
  std::vector<int> named_;
  std::vector<const char*> used_;
};

std::string joinClauses(const std::vector<std::string>& clauses, Rng& rng) {
  std::string out;
  for (std::size_t i = 0; i < clauses.size(); ++i) {
    if (i == 0) {
      out = clauses[i];
    } else if (i + 1 == clauses.size()) {
      out += rng.chance(0.5) ? " and " + clauses[i] : ", then " + clauses[i];
    } else {
      out += ", " + clauses[i];
    }
  }
  return out;
}

}  // namespace

InstructionWriter::InstructionWriter(const NavGraph& graph, const std::vector<RoomInfo>& rooms,
                                     const std::vector<SceneObjectInfo>& objects)
    : graph_(graph), rooms_(rooms), objects_(objects) {
  node_room_.assign(static_cast<std::size_t>(graph.size()), -1);
  for (int i = 0; i < graph.size(); ++i) {
    const Eigen::Vector3d fp = graph.floorPoint(i);
    int best = -1;
    for (std::size_t r = 0; r < rooms.size(); ++r) {
      const RoomInfo& room = rooms[r];
      if (!room.box.contains(fp.head<2>()) || room.floor_z > fp.z() + 0.3) continue;
      if (best < 0 || room.floor_z > rooms[static_cast<std::size_t>(best)].floor_z) {
        best = static_cast<int>(r);
      }
    }
    node_room_[static_cast<std::size_t>(i)] = best;
  }
  std::map<std::string, int> room_ix;
  for (std::size_t r = 0; r < rooms.size(); ++r) room_ix[rooms[r].id] = static_cast<int>(r);
  for (const SceneObjectInfo& o : objects) {
    const auto it = o.room.empty() ? room_ix.end() : room_ix.find(o.room);
    const int r = it == room_ix.end() ? -1 : it->second;
    object_room_.push_back(r);
    object_floor_.push_back(r >= 0 ? rooms[static_cast<std::size_t>(r)].floor_z
                                   : o.center.z() - o.size.z() / 2.0);
  }
}

bool InstructionWriter::sameStorey(int object, int node) const {
  const int r = roomOf(node);
  const double floor_z =
      r >= 0 ? rooms_[static_cast<std::size_t>(r)].floor_z : graph_.floorPoint(node).z();
  return std::abs(object_floor_[static_cast<std::size_t>(object)] - floor_z) < 0.5;
}

int InstructionWriter::nearestObject(int node, double max_m) const {
  const Eigen::Vector3d p = graph_.position(node);
  const int room = roomOf(node);
  int best = -1;
  double best_d = max_m;
  bool best_in_room = false;
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const int o = static_cast<int>(k);
    if (!sameStorey(o, node)) continue;
    const double d = (objects_[k].center - p).norm();  // from the camera
    if (d > max_m) continue;
    const bool in_room = room >= 0 && object_room_[k] == room;
    // Objects in the node's room first, then the nearest.
    if (best < 0 || (in_room && !best_in_room) || (in_room == best_in_room && d < best_d)) {
      best = o;
      best_d = d;
      best_in_room = in_room;
    }
  }
  return best;
}

InstructionWriter::Summary InstructionWriter::summarise(const std::vector<int>& path,
                                                        double heading_rad) const {
  Summary s;
  s.start_room = roomOf(path.front());
  s.goal_room = roomOf(path.back());
  s.goal_object = nearestObject(path.back(), kNearObjectM);
  s.start_object = nearestObject(path.front(), kNearObjectM);
  if (s.start_object == s.goal_object) s.start_object = -1;
  if (s.start_room >= 0) s.rooms.push_back({s.start_room, 0});
  int climbed = 0;  // stairs since the last room change

  double prev_heading = heading_rad;
  int prev_vertical = 0;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const int a = path[k];
    const int b = path[k + 1];
    const Eigen::Vector3d d = graph_.position(b) - graph_.position(a);
    const double horizontal = d.head<2>().norm();
    const double heading = horizontal > 1e-6 ? headingOf(d.x(), d.y()) : prev_heading;
    const double turn = wrapPi(heading - prev_heading);
    const int vertical = d.z() > kStairsDzM ? 1 : (d.z() < -kStairsDzM ? -1 : 0);
    if (k == 0 || std::abs(turn) >= kLegTurnRad || vertical != prev_vertical) {
      Summary::Leg leg;
      leg.turn_rad = turn;
      leg.vertical = vertical;
      s.legs.push_back(leg);
    }
    Summary::Leg& leg = s.legs.back();
    if (vertical != 0 && s.stairs == 0) s.stairs = vertical;
    if (vertical != 0) climbed = vertical;
    const int rb = roomOf(b);
    if (rb >= 0 && rb != roomOf(a)) {
      leg.rooms_entered.push_back(rb);
      s.rooms.push_back({rb, climbed});
      climbed = 0;
    }
    if (horizontal > kLandmarkMinM && vertical == 0) {
      const Eigen::Vector2d pa = graph_.position(a).head<2>();
      const Eigen::Vector2d u = d.head<2>() / horizontal;
      const Eigen::Vector2d right(u.y(), -u.x());
      std::vector<std::pair<double, int>> scored;
      for (std::size_t o = 0; o < objects_.size(); ++o) {
        const int oi = static_cast<int>(o);
        if (oi == s.goal_object || !(sameStorey(oi, a) || sameStorey(oi, b))) continue;
        if (!rooms_.empty() && (object_room_[o] < 0 ||
                                (object_room_[o] != roomOf(a) && object_room_[o] != roomOf(b)))) {
          continue;
        }
        const Eigen::Vector2d q = objects_[o].center.head<2>() - pa;
        const double t = q.dot(u);
        const double lateral = q.dot(right);
        if (t < 0.0 || t > horizontal) continue;
        if (std::abs(lateral) < kLandmarkMinM || std::abs(lateral) > kLandmarkMaxM) continue;
        scored.emplace_back(-(salience(objects_[o].label) - 0.4 * std::abs(lateral)), oi);
      }
      std::sort(scored.begin(), scored.end());
      for (const auto& scored_object : scored) {
        const auto oi = scored_object.second;  // a copy: the lambda below captures it
        const bool seen = std::any_of(leg.landmarks.begin(), leg.landmarks.end(),
                                      [&](const Summary::Landmark& l) { return l.object == oi; });
        if (seen) continue;
        const Eigen::Vector2d q = objects_[static_cast<std::size_t>(oi)].center.head<2>() - pa;
        leg.landmarks.push_back({oi, q.dot(right) > 0 ? 1 : -1});
      }
    }
    prev_heading = heading;
    prev_vertical = vertical;
  }
  // A leg with nothing to say but a turn is folded into the next leg's turn when both turn the
  // same way (three small left turns read as one turn). Two folds are never made:
  // - of the first leg: its turn, from the start heading, is the first move, and folding it
  //   would name the next leg's turn instead (or a turn where the first move is straight on);
  // - of turns that add up to half a turn or more: the sum would wrap round and name the other
  //   side (129 deg right then 150 deg right is not a left turn).
  std::vector<Summary::Leg> legs;
  for (std::size_t i = 0; i < s.legs.size(); ++i) {
    Summary::Leg leg = s.legs[i];
    if (legs.size() >= 2) {
      const Summary::Leg& prev = legs.back();
      const bool bare = prev.vertical == 0 && prev.landmarks.empty() && prev.rooms_entered.empty();
      const double sum = prev.turn_rad + leg.turn_rad;
      if (bare && leg.vertical == 0 && (prev.turn_rad > 0) == (leg.turn_rad > 0) &&
          std::abs(sum) < kPi) {
        leg.turn_rad = sum;
        legs.pop_back();
      }
    }
    legs.push_back(leg);
  }
  s.legs = legs;
  return s;
}

Instruction InstructionWriter::write(const std::vector<int>& path, double heading_rad,
                                     InstructionStyle style, Rng& rng) const {
  NAVBRIDGE_CHECK(path.size() >= 2, "InstructionWriter::write: a path needs two nodes");
  Instruction out;
  if (!canDescribe()) return out;
  const Summary s = summarise(path, heading_rad);
  Composer c(rooms_, objects_, rng);
  std::vector<int> used;
  if (s.goal_object >= 0) used.push_back(s.goal_object);
  auto fresh = [&](const Summary::Leg& leg, std::size_t max) {
    std::vector<Summary::Landmark> out_marks;
    for (const Summary::Landmark& l : leg.landmarks) {
      if (out_marks.size() >= max) break;
      if (std::find(used.begin(), used.end(), l.object) != used.end()) continue;
      // Skip an object right next to one already named (a tv on its stand).
      const Eigen::Vector2d p = objects_[static_cast<std::size_t>(l.object)].center.head<2>();
      const bool crowded = std::any_of(used.begin(), used.end(), [&](int u) {
        return (objects_[static_cast<std::size_t>(u)].center.head<2>() - p).norm() < 0.6;
      });
      used.push_back(l.object);
      if (crowded) continue;
      out_marks.push_back(l);
    }
    return out_marks;
  };
  const bool known_rooms = s.start_room >= 0;
  std::string text;

  if (style == InstructionStyle::kRooms && known_rooms) {
    // Room to room; a change of storey within one kind of room (a hallway) is said as the
    // stairs alone.
    const auto& rooms = s.rooms;
    if (rooms.size() <= 1) {
      std::string first =
          replaceAll(c.pick({"Stay in {r} and ", "Remain in {r} and "}), "r", c.room(s.start_room));
      std::string clause;
      if (s.stairs != 0) clause = c.stairs(s.stairs);
      for (const Summary::Leg& leg : s.legs) {
        if (!clause.empty()) break;
        for (const auto& l : fresh(leg, 1)) {
          clause = c.pass(l.object, l.side);
          break;
        }
      }
      if (clause.empty()) clause = c.pick({"walk a few steps", "move across it"});
      text = first + clause + ". ";
    } else {
      std::string t = replaceAll(c.pick({"Leave {r}", "Exit {r}", "Walk out of {r}"}), "r",
                                 c.room(rooms.front().room));
      for (std::size_t k = 1; k < rooms.size(); ++k) {
        const bool last = k + 1 == rooms.size();
        const std::string r = c.roomAfter(rooms[k].room, rooms[k - 1].room);
        const bool same_type = rooms_[static_cast<std::size_t>(rooms[k].room)].type ==
                               rooms_[static_cast<std::size_t>(rooms[k - 1].room)].type;
        if (rooms[k].stairs != 0) {
          t += ", " + c.stairs(rooms[k].stairs);
          if (!same_type) t += (last ? " into " : " to ") + r;
        } else if (last) {
          t +=
              replaceAll(c.pick({" and go into {r}", " into {r}", " and continue to {r}"}), "r", r);
        } else {
          t += replaceAll(c.pick({" and go through {r}", ", pass through {r}", ", cross {r}"}), "r",
                          r);
        }
      }
      text = t + ". ";
    }
    text += c.stop(s.goal_object, s.goal_room, false);
  } else if (style == InstructionStyle::kLandmarks ||
             (style == InstructionStyle::kRooms && !known_rooms)) {
    // The landmarks in passing.
    std::vector<std::string> marks;
    for (const Summary::Leg& leg : s.legs) {
      for (const auto& l : fresh(leg, 1)) marks.push_back(c.object(l.object));
      if (marks.size() >= 2) break;
    }
    std::string t = style == InstructionStyle::kRooms
                        ? c.pick({"From where you stand, make your way", "From here, head"})
                        : c.pick({"Make your way", "Find your way", "Navigate", "Travel"});
    if (s.stairs != 0) {
      t += s.stairs > 0 ? c.pick({" up the stairs", " via the staircase"})
                        : c.pick({" down the stairs", " via the staircase"});
    }
    if (!marks.empty()) {
      t += " past " + marks[0];
      if (marks.size() > 1) t += " and " + marks[1];
    }
    if (s.goal_room >= 0 && s.goal_room != s.start_room) {
      t += " to " + c.room(s.goal_room);
    } else if (marks.empty() && s.stairs == 0) {
      t += c.pick({" forward", " ahead"});
    }
    std::string stop = c.stop(s.goal_object, -1, false);
    stop[0] = static_cast<char>(stop[0] - 'A' + 'a');
    text = t + ", then " + stop;
  } else {
    // Turn by turn (kStepByStep), or the long narrative.
    const bool narrative = style == InstructionStyle::kNarrative;
    std::vector<std::string> sentences;
    if (narrative && known_rooms) {
      std::string t = replaceAll(
          c.pick({"You are starting in {r}", "You begin in {r}", "Your walk starts in {r}"}), "r",
          c.room(s.start_room));
      if (s.start_object >= 0) {
        t += replaceAll(c.pick({", next to {o}", ", close to {o}", ", near {o}"}), "o",
                        c.object(s.start_object));
        used.push_back(s.start_object);
      }
      sentences.push_back(t + ".");
    }
    int current = s.start_room;
    bool left_start = false;
    std::vector<std::string> pending;  // a bare turn, said together with the next leg
    for (std::size_t i = 0; i < s.legs.size(); ++i) {
      const Summary::Leg& leg = s.legs[i];
      std::vector<std::string> clauses = pending;
      pending.clear();
      const std::string turn = c.turn(leg.turn_rad);
      if (!turn.empty()) {
        clauses.push_back(turn);
      } else if (i == 0) {
        clauses.push_back(c.pick({"walk forward", "go straight ahead", "move ahead"}));
      }
      const std::size_t bare = clauses.size();
      if (leg.vertical != 0) clauses.push_back(c.stairs(leg.vertical));
      for (const auto& l : fresh(leg, narrative ? 2 : 1)) {
        clauses.push_back(c.pass(l.object, l.side));
      }
      for (const int r : leg.rooms_entered) {
        const bool same_type = current >= 0 && rooms_[static_cast<std::size_t>(current)].type ==
                                                   rooms_[static_cast<std::size_t>(r)].type;
        if (leg.vertical != 0 && same_type) {
          current = r;  // up or down the stairs within the hallway: the stairs say it
          continue;
        }
        if (!left_start && current >= 0) {
          clauses.push_back(c.leave(current));
        }
        clauses.push_back(c.enter(r, current));
        left_start = true;
        current = r;
      }
      if (clauses.size() == bare && clauses.size() < 3) {
        pending = clauses;
        continue;
      }
      if (clauses.empty()) clauses.push_back(c.pick({"keep going", "continue straight"}));
      std::string sentence = capitalised(joinClauses(clauses, rng)) + ".";
      if (!sentences.empty() && rng.chance(0.3)) {
        sentence = c.pick({"Then ", "Next, ", "After that, "}) + joinClauses(clauses, rng) + ".";
      }
      sentences.push_back(sentence);
    }
    std::string stop = c.stop(s.goal_object, s.goal_room, narrative);
    if (!pending.empty() && narrative) {
      sentences.push_back(capitalised(joinClauses(pending, rng)) + ".");
    } else if (!pending.empty()) {
      // A last bare turn goes with the stop: "Turn left and stop by ...".
      stop[0] = static_cast<char>(stop[0] - 'A' + 'a');
      stop = capitalised(joinClauses(pending, rng)) + " and " + stop;
    }
    sentences.push_back(stop);
    for (std::size_t i = 0; i < sentences.size(); ++i) text += (i ? " " : "") + sentences[i];
  }
  out.text = text;
  out.object_ids = c.named();
  return out;
}

std::vector<Instruction> InstructionWriter::writeSet(const std::vector<int>& path,
                                                     double heading_rad, int count, bool narrative,
                                                     Rng& rng) const {
  NAVBRIDGE_CHECK(count >= 1 && count <= 3, "InstructionWriter::writeSet: count must be 1..3");
  std::vector<Instruction> out;
  if (count == 1 && narrative) {
    out.push_back(write(path, heading_rad, InstructionStyle::kNarrative, rng));
    return out;
  }
  // The three styles open with different words, so their texts always differ.
  const InstructionStyle styles[] = {InstructionStyle::kStepByStep, InstructionStyle::kRooms,
                                     InstructionStyle::kLandmarks};
  for (int k = 0; k < count; ++k) out.push_back(write(path, heading_rad, styles[k], rng));
  return out;
}

}  // namespace navbridge::bridge::worldgen
