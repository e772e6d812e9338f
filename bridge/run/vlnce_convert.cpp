#include "bridge/run/vlnce_convert.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "bridge/motion/planner.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/pose.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

// The ring search of a repair: every kRepairRingStepM, 16 directions (Planner::plan's start snap).
constexpr double kRepairRingStepM = 0.03;

Eigen::Isometry3d standingAt(const Eigen::Vector3d& p_W) {
  sim::PlanarPose pose;
  pose.x_m = p_W.x();
  pose.y_m = p_W.y();
  pose.z_m = p_W.z();
  return sim::toIsometry(pose);
}

// The seed validateEdge (and the embodied bridge) gives the plan of the edge from -> to.
std::uint64_t edgeSeed(int from, int to) {
  return (static_cast<std::uint64_t>(from) << 32) ^ static_cast<std::uint64_t>(to);
}

// The walking-surface point under a node's floor point: the floor of the node itself (as the
// planner's snap takes it), or the floor point when the surface has no support there.
Eigen::Vector3d projectNode(const Planner& planner, const Eigen::Vector3d& floor_W) {
  const auto p =
      planner.surfacePoint(floor_W.x(), floor_W.y(), planner.surfaceTop(floor_W.z(), floor_W.z()));
  return p ? *p : floor_W;
}

std::string labelOf(const std::vector<SceneObjectInfo>& objects, int id) {
  for (const auto& o : objects) {
    if (o.id == id) return o.label;
  }
  return "";
}

std::optional<std::int64_t> integerId(const std::string& s) {
  if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  return std::stoll(s);
}

void checkRequest(const ConvertRequest& o) {
  if (o.robot.empty()) throw InputError("--robot", "", "give the robot body to convert for");
  if (!(o.repair_radius_m >= 0.0) || !std::isfinite(o.repair_radius_m))
    throw InputError("--repair-radius", "", "expected a distance >= 0 in metres");
  if (!(o.max_detour >= 1.0))
    throw InputError("--max-detour", "", "expected a ratio >= 1 (plan length / straight)");
  if (!(o.goal_radius_m > 0.0) || !std::isfinite(o.goal_radius_m))
    throw InputError("--goal-radius", "", "expected a radius > 0 in metres");
  if (o.episodes.empty() && o.episode_sets.empty())
    throw InputError("--episodes/--episode-set", "", "give the episodes to convert");
}

Json countsJson(const std::vector<const ConvertedEpisode*>& episodes) {
  Json out = Json::object();
  int kept = 0;
  int repaired = 0;
  int dropped = 0;
  Json repaired_by = Json::object();
  Json dropped_by = Json::object();
  for (const ConvertedEpisode* e : episodes) {
    switch (e->status) {
      case ConvertStatus::kKept:
        ++kept;
        break;
      case ConvertStatus::kRepaired:
        ++repaired;
        repaired_by[e->reason] = repaired_by.value(e->reason, 0) + 1;
        break;
      case ConvertStatus::kDropped:
        ++dropped;
        dropped_by[e->reason] = dropped_by.value(e->reason, 0) + 1;
        break;
    }
  }
  out["episodes"] = episodes.size();
  out["kept"] = kept;
  out["repaired"] = repaired;
  out["dropped"] = dropped;
  out["repaired_by_reason"] = repaired_by;
  out["dropped_by_reason"] = dropped_by;
  return out;
}

std::string splitFile(const std::string& split) { return split + "/" + split + ".json.gz"; }

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot open the file for writing");
  out << text;
  if (!out) throw InputError(path, "", "cannot write the file");
}

}  // namespace

const char* convertStatusName(ConvertStatus status) {
  switch (status) {
    case ConvertStatus::kKept:
      return "kept";
    case ConvertStatus::kRepaired:
      return "repaired";
    case ConvertStatus::kDropped:
      return "dropped";
  }
  return "unknown";
}

ConvertResult convertEpisodes(const ConvertRequest& request) {
  checkRequest(request);
  ValidateRequest v;
  static_cast<WorldSource&>(v) = request;
  v.robots = {request.robot};
  v.episodes = request.episodes;
  v.episode_sets = request.episode_sets;
  v.planner = request.planner;
  v.threads = request.threads;
  v.quiet = request.quiet;
  const ValidationInputs in = loadValidationInputs(v);
  for (const auto& split : in.splits) {
    if (split.empty() || split == "." || split == "..")
      throw InputError("--episodes", "",
                       "an episode file's name gives no split: \"" + split + "\"");
  }
  std::vector<RobotValidation> validated = validateInputs(in, request.quiet);

  ConvertResult result;
  result.robot = in.bodies.front().name;
  result.robot_file = request.robot;
  result.options = request;
  result.validation = std::move(validated.front());
  const sim::BodySpec& body = in.bodies.front();
  const NavGraphSet& graphs = in.worlds.graphs();
  std::map<std::string, const GraphValidation*> verdicts;
  for (const auto& g : result.validation.graphs) verdicts[g.scan] = &g;
  std::map<std::string, std::unique_ptr<Planner>> planners;
  std::map<std::string, std::int64_t> next_id;                              // per split
  std::map<std::string, std::map<std::string, std::int64_t>> path_numbers;  // per split
  const std::vector<SceneObjectInfo> no_objects;

  for (std::size_t i = 0; i < in.episodes.size(); ++i) {
    const Episode& e = in.episodes[i];
    const PathValidation& pv = result.validation.paths[i];
    ConvertedEpisode c;
    c.instr_id = e.instr_id;
    c.scan = e.scan;
    c.split = in.splits[i];
    c.group = in.groups[i];
    const std::int64_t episode_id = ++next_id[c.split];
    auto& numbers = path_numbers[c.split];
    const std::int64_t path_number =
        numbers.emplace(e.path_id, static_cast<std::int64_t>(numbers.size()) + 1).first->second;
    const NavGraph& graph = graphs.scan(e.scan);
    const GraphValidation& gv = *verdicts.at(e.scan);
    auto objects_it = in.objects.find(e.scan);
    const std::vector<SceneObjectInfo>& objects =
        objects_it == in.objects.end() ? no_objects : objects_it->second;

    if (!pv.executable) {
      c.status = ConvertStatus::kDropped;
      c.reason = pv.reason;
      c.first_failing_edge = pv.first_failing_edge;
      result.episodes.push_back(std::move(c));
      continue;
    }
    // The distinct consecutive nodes of the reference path (validatePath's hops).
    std::vector<int> nodes;
    for (const auto& vp : e.path) {
      const int ix = *graph.find(vp);
      if (nodes.empty() || nodes.back() != ix) nodes.push_back(ix);
    }
    double geodesic_m = 0.0;
    int worst_hop = -1;
    for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
      const EdgeValidation* ev = gv.find(nodes[k], nodes[k + 1]);
      NAVBRIDGE_CHECK(ev != nullptr && edgeExecutable(ev->verdict),
                      "an executable path has a hop with no executable verdict");
      geodesic_m +=
          ev->plan_ratio * (graph.floorPoint(nodes[k + 1]) - graph.floorPoint(nodes[k])).norm();
      if (ev->plan_ratio > c.max_plan_ratio) {
        c.max_plan_ratio = ev->plan_ratio;
        worst_hop = static_cast<int>(k);
      }
    }
    if (c.max_plan_ratio > request.max_detour) {
      c.status = ConvertStatus::kDropped;
      c.reason = "detour-too-long";
      c.first_failing_edge = graph.viewpointId(nodes[static_cast<std::size_t>(worst_hop)]) + "->" +
                             graph.viewpointId(nodes[static_cast<std::size_t>(worst_hop) + 1]);
      c.detail = fmt::format("a plan {:.2f} times the straight distance (--max-detour {:g})",
                             c.max_plan_ratio, request.max_detour);
      result.episodes.push_back(std::move(c));
      continue;
    }

    auto& planner_slot = planners[e.scan];
    if (!planner_slot)
      planner_slot =
          std::make_unique<Planner>(*in.worlds.world(e.scan).collision, body, in.config.planner);
    const Planner& planner = *planner_slot;
    const sim::CollisionWorld& world = *in.worlds.world(e.scan).collision;
    std::vector<Eigen::Vector3d> points_W;
    for (int n : nodes) points_W.push_back(projectNode(planner, graph.floorPoint(n)));

    // The start: where the body stands, or the nearest free floor next to it.
    const sim::CollisionCheck at_start = world.check(body, standingAt(points_W.front()));
    if (at_start.colliding) {
      const Eigen::Vector3d p0 = points_W.front();
      const double top = planner.surfaceTop(p0.z(), p0.z());
      std::optional<Eigen::Vector3d> repaired;
      for (double r = kRepairRingStepM; r <= request.repair_radius_m + 1e-9 && !repaired;
           r += kRepairRingStepM) {
        for (int k = 0; k < 16 && !repaired; ++k) {
          const double a = kTwoPi * k / 16.0;
          const auto q =
              planner.surfacePoint(p0.x() + r * std::cos(a), p0.y() + r * std::sin(a), top);
          if (!q || std::abs(q->z() - p0.z()) > body.max_step_height_m ||
              !world.isFree(body, standingAt(*q)))
            continue;
          // The first hop must still plan from there.
          if (nodes.size() > 1 &&
              planner.plan(*q, graph.floorPoint(nodes[1]), edgeSeed(nodes[0], nodes[1])).status !=
                  PlanStatus::kPlanned)
            continue;
          repaired = q;
        }
      }
      const std::string label = labelOf(objects, at_start.object_id);
      const std::string touching =
          label.empty() ? (at_start.object_id >= 0 ? fmt::format("object {}", at_start.object_id)
                                                   : std::string("the scene's structure"))
                        : label;
      if (!repaired) {
        c.status = ConvertStatus::kDropped;
        c.reason = "start-not-repairable";
        c.detail = fmt::format(
            "the body touches {} at the start and no free floor lies within "
            "{:g} m (--repair-radius)",
            touching, request.repair_radius_m);
        result.episodes.push_back(std::move(c));
        continue;
      }
      c.status = ConvertStatus::kRepaired;
      c.reason = "start-in-collision";
      c.repair_m = (*repaired - p0).head<2>().norm();
      c.detail = fmt::format("the body touches {} at the start; moved {:.2f} m to free floor",
                             touching, c.repair_m);
      points_W.front() = *repaired;
    }

    VlnceEpisode out;
    out.episode_id = episode_id;
    out.trajectory_id = integerId(e.path_id).value_or(path_number);
    out.scene_id = "mp3d/" + e.scan + "/" + e.scan + ".glb";
    out.scan = e.scan;
    out.start_W = points_W.front();
    out.start_rotation = vlnceRotation(e.heading_rad);
    VlnceGoal goal;
    goal.position_W = points_W.back();
    goal.radius_m = request.goal_radius_m;
    out.goals.push_back(goal);
    out.reference_path_W = points_W;
    out.geodesic_distance_m = geodesic_m + c.repair_m;
    out.instruction.text = e.instruction;
    if (!e.language.empty()) {
      out.instruction.instruction_id = e.instr_id;
      out.instruction.language = e.language;
    }
    c.episode_id = episode_id;
    result.files[c.split].episodes.push_back(std::move(out));
    result.episodes.push_back(std::move(c));
  }
  // R2R-CE files carry instruction tokens and their vocabulary (Habitat's R2R loader reads it):
  // one vocabulary over every R2R instruction converted, so that all files index alike.
  std::vector<std::string> r2r_texts;
  for (const auto& [split, file] : result.files) {
    for (const auto& e : file.episodes) {
      if (!e.instruction.language) r2r_texts.push_back(e.instruction.text);
    }
  }
  if (!r2r_texts.empty()) {
    const Json vocab = instructionVocab(r2r_texts);
    for (auto& [split, file] : result.files) {
      bool r2r = false;
      for (auto& e : file.episodes) {
        if (e.instruction.language) continue;
        e.instruction.tokens = instructionTokens(e.instruction.text, vocab);
        r2r = true;
      }
      if (r2r) file.instruction_vocab = vocab;
    }
  }
  return result;
}

std::string convertedEpisodeJson(const ConvertResult& result, const ConvertedEpisode& e) {
  Json j = Json::object();
  j["instr_id"] = e.instr_id;
  j["scan"] = e.scan;
  j["split"] = e.split;
  j["group"] = e.group;
  j["robot"] = result.robot;
  j["status"] = convertStatusName(e.status);
  j["reason"] = e.reason.empty() ? Json() : Json(e.reason);
  j["detail"] = e.detail.empty() ? Json() : Json(e.detail);
  j["first_failing_edge"] = e.first_failing_edge.empty() ? Json() : Json(e.first_failing_edge);
  j["repair_m"] = e.repair_m;
  j["max_plan_ratio"] = e.max_plan_ratio;
  j["episode_id"] = e.episode_id < 0 ? Json() : Json(e.episode_id);
  return j.dump();
}

std::string convertSummaryJson(const ConvertResult& result) {
  Json j = Json::object();
  j["command"] = "convert";
  j["robot"] = result.robot;
  j["robot_file"] = result.robot_file;
  Json options = Json::object();
  options["repair_radius_m"] = result.options.repair_radius_m;
  options["max_detour"] =
      std::isfinite(result.options.max_detour) ? Json(result.options.max_detour) : Json();
  options["goal_radius_m"] = result.options.goal_radius_m;
  j["options"] = options;
  std::vector<const ConvertedEpisode*> all;
  std::map<std::string, std::vector<const ConvertedEpisode*>> by_split;
  for (const auto& e : result.episodes) {
    all.push_back(&e);
    by_split[e.split].push_back(&e);
  }
  j["totals"] = countsJson(all);
  Json splits = Json::object();
  for (const auto& [split, episodes] : by_split) {
    Json s = countsJson(episodes);
    s["file"] = result.files.count(split) ? Json(splitFile(split)) : Json();
    splits[split] = s;
  }
  j["by_split"] = splits;
  return j.dump(2) + "\n";
}

std::string convertTable(const ConvertResult& result) {
  std::map<std::string, std::vector<const ConvertedEpisode*>> by_split;
  std::vector<const ConvertedEpisode*> all;
  for (const auto& e : result.episodes) {
    by_split[e.split].push_back(&e);
    all.push_back(&e);
  }
  std::string out = fmt::format("robot {} ({})\n", result.robot, result.robot_file);
  out += fmt::format("{:<22} {:>8} {:>6} {:>8} {:>7}  {}\n", "split", "episodes", "kept",
                     "repaired", "dropped", "dropped by reason");
  const auto row = [&](const std::string& name, const std::vector<const ConvertedEpisode*>& es) {
    const Json c = countsJson(es);
    std::string reasons;
    for (const auto& [reason, n] : c["dropped_by_reason"].items())
      reasons += (reasons.empty() ? "" : ", ") + reason + " " + std::to_string(n.get<int>());
    out += fmt::format("{:<22} {:>8} {:>6} {:>8} {:>7}  {}\n", name, es.size(),
                       c["kept"].get<int>(), c["repaired"].get<int>(), c["dropped"].get<int>(),
                       reasons.empty() ? "-" : reasons);
  };
  for (const auto& [split, es] : by_split) row(split, es);
  if (by_split.size() > 1) row("total", all);
  return out;
}

std::vector<ConvertOutput> conversionOutputs(const ConvertResult& result,
                                             const std::string& out_dir) {
  std::vector<ConvertOutput> out;
  for (const auto& [split, file] : result.files) {
    (void)file;
    out.push_back({(fs::path(out_dir) / splitFile(split)).string(), "a VLN-CE episode file",
                   &isVlnceEpisodeFile});
  }
  out.push_back({(fs::path(out_dir) / "episodes.jsonl").string(), "a convert episode log",
                 &isConvertEpisodeLog});
  out.push_back(
      {(fs::path(out_dir) / "summary.json").string(), "a convert summary", &isConvertSummary});
  return out;
}

void writeConversion(const ConvertResult& result, const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir, "", "cannot create the folder: " + ec.message());
  for (const auto& [split, file] : result.files) {
    const fs::path dir = fs::path(out_dir) / split;
    fs::create_directories(dir, ec);
    if (ec) throw InputError(dir.string(), "", "cannot create the folder: " + ec.message());
    writeVlnceEpisodes(file, (fs::path(out_dir) / splitFile(split)).string());
  }
  std::string lines;
  for (const auto& e : result.episodes) lines += convertedEpisodeJson(result, e) + "\n";
  writeText((fs::path(out_dir) / "episodes.jsonl").string(), lines);
  writeText((fs::path(out_dir) / "summary.json").string(), convertSummaryJson(result));
}

bool isConvertSummary(const std::string& path) {
  try {
    const Json j = parseJson(readFileText(path), path);
    return j.is_object() && j.value("command", "") == "convert";
  } catch (const InputError&) {
    return false;
  }
}

bool isConvertEpisodeLog(const std::string& path) {
  try {
    const std::vector<Json> lines = parseJsonLines(readFileText(path), path);
    for (const auto& l : lines) {
      if (!l.is_object() || !l.contains("instr_id") || !l.contains("status") ||
          !l.contains("robot"))
        return false;
    }
    return !lines.empty();
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace navbridge::bridge
