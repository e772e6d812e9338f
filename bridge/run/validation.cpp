// Validation itself: edge verdicts, graphs, paths and trajectories. The output files, tables
// and PNGs are in validation_output.cpp.

#include "bridge/run/validation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/parallel.h"
#include "sim/pose.h"

namespace navbridge::bridge {
namespace {

Eigen::Isometry3d standingAt(const Eigen::Vector3d& p_W) {
  sim::PlanarPose pose;
  pose.x_m = p_W.x();
  pose.y_m = p_W.y();
  pose.z_m = p_W.z();
  return sim::toIsometry(pose);
}

// The sample of Planner::walkStraight that failed: walkStraight walks n = ceil(len / resolution)
// samples after the start and stops at the first bad one, so the failing sample is the one
// after the last point it kept.
Eigen::Vector3d failingSample(const SurfaceWalk& walk, const Eigen::Vector3d& from,
                              const Eigen::Vector3d& to, double resolution_m) {
  const Eigen::Vector2d d = (to - from).head<2>();
  const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / resolution_m)));
  const double t = std::min(1.0, static_cast<double>(walk.points_W.size()) / n);
  return from + t * (to - from);
}

// Lateral clearance at one pose: the largest radius margin (up to kClearanceCapM, to
// kClearanceResolutionM) by which the body could be wider and still be free. The body's query
// cylinder starts at its step height, so sim::CollisionWorld::clearance() always reports the
// floor under the body at that height; growing the radius measures obstacles instead.
double lateralClearance(const sim::CollisionWorld& world, const sim::BodySpec& body,
                        const Eigen::Vector3d& p_W, double cap_m) {
  const Eigen::Isometry3d X_WB = standingAt(p_W);
  if (!world.isFree(body, X_WB)) return 0.0;
  sim::BodySpec wide = body;
  wide.radius_m = body.radius_m + cap_m;
  if (world.isFree(wide, X_WB)) return cap_m;
  double lo = 0.0;
  double hi = cap_m;
  while (hi - lo > kClearanceResolutionM) {
    const double mid = 0.5 * (lo + hi);
    wide.radius_m = body.radius_m + mid;
    (world.isFree(wide, X_WB) ? lo : hi) = mid;
  }
  return lo;
}

// The minimum over the samples: each sample only needs to be measured below the smallest value
// so far (one check when it is not smaller), which keeps the wide, costly cylinders rare.
double minClearance(const sim::CollisionWorld& world, const sim::BodySpec& body,
                    const std::vector<Eigen::Vector3d>& points_W, double step_m,
                    double resolution_m) {
  double best = kClearanceCapM;
  if (points_W.empty()) return 0.0;
  const std::size_t stride =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(step_m / resolution_m)));
  for (std::size_t i = 0; i < points_W.size() && best > 0.0; i += stride)
    best = std::min(best, lateralClearance(world, body, points_W[i], best));
  if ((points_W.size() - 1) % stride != 0 && best > 0.0)
    best = std::min(best, lateralClearance(world, body, points_W.back(), best));
  return best;
}

std::string labelOf(const std::vector<SceneObjectInfo>& objects, int id) {
  if (id < 0) return "";
  for (const auto& o : objects) {
    if (o.id == id) return o.label;
  }
  return "";
}

std::string edgeName(const NavGraph& graph, int from, int to) {
  return graph.viewpointId(from) + "->" + graph.viewpointId(to);
}

// What structure (no object of objects.json) stops the straight walk from a to b, seen with a
// thin body (kThinRadiusM) on the line and on two flank lines kOpeningHalfWidthM (or the body's
// radius, when wider) to either side: a "door frame" when the line is free and both flanks are
// not (the line passes an opening and the body touches its sides), a "wall" otherwise (the line
// runs into it, or structure on one side only: a wall beside the path, a corner).
std::string structureKind(const sim::CollisionWorld& world, const sim::BodySpec& body,
                          const PlannerConfig& config, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b, double top) {
  constexpr double kThinRadiusM = 0.02;
  constexpr double kOpeningHalfWidthM = 0.6;
  sim::BodySpec thin = body;
  thin.radius_m = std::min(body.radius_m, kThinRadiusM);
  const Planner planner(world, thin, config);
  const auto hitsStructure = [&](const Eigen::Vector3d& offset) {
    const SurfaceWalk w = planner.walkStraight(a + offset, b + offset, top);
    return !w.ok && w.cause == "collision" && w.object_id < 0;
  };
  if (hitsStructure(Eigen::Vector3d::Zero())) return "wall";
  const Eigen::Vector3d d(b.x() - a.x(), b.y() - a.y(), 0.0);
  if (d.norm() <= 0.0) return "wall";
  const Eigen::Vector3d flank = Eigen::Vector3d(-d.y(), d.x(), 0.0).normalized() *
                                (std::max(body.radius_m, kOpeningHalfWidthM) - thin.radius_m);
  if (hitsStructure(flank) && hitsStructure(-flank)) return "door frame";
  return "wall";
}

}  // namespace

const char* edgeVerdictName(EdgeVerdict verdict) {
  switch (verdict) {
    case EdgeVerdict::kFree:
      return "free";
    case EdgeVerdict::kDetour:
      return "detour";
    case EdgeVerdict::kBlocked:
      return "blocked";
    case EdgeVerdict::kHeadroom:
      return "headroom";
    case EdgeVerdict::kStep:
      return "step";
    case EdgeVerdict::kSlope:
      return "slope";
    case EdgeVerdict::kNoFloor:
      return "no-floor";
  }
  return "unknown";
}

const std::vector<EdgeVerdict>& allEdgeVerdicts() {
  static const std::vector<EdgeVerdict> all = {
      EdgeVerdict::kFree, EdgeVerdict::kDetour, EdgeVerdict::kBlocked, EdgeVerdict::kHeadroom,
      EdgeVerdict::kStep, EdgeVerdict::kSlope,  EdgeVerdict::kNoFloor};
  return all;
}

bool edgeExecutable(EdgeVerdict verdict) {
  return verdict == EdgeVerdict::kFree || verdict == EdgeVerdict::kDetour;
}

const EdgeValidation* GraphValidation::find(int from, int to) const {
  auto it = lookup.find({from, to});
  if (it == lookup.end() && !directed) it = lookup.find({to, from});
  return it == lookup.end() ? nullptr : &edges[it->second];
}

EdgeValidation validateEdge(const sim::CollisionWorld& world, const NavGraph& graph,
                            const sim::BodySpec& body, int from, int to,
                            const ValidationConfig& config,
                            const std::vector<SceneObjectInfo>& objects) {
  NAVBRIDGE_CHECK(config.clearance_step_m > 0.0, "clearance_step_m must be positive");
  EdgeValidation out;
  out.from = from;
  out.to = to;
  const Planner planner(world, body, config.planner);
  const Eigen::Vector3d a = graph.floorPoint(from);
  const Eigen::Vector3d b = graph.floorPoint(to);
  const double top = planner.surfaceTop(a.z(), b.z());
  const SurfaceWalk walk = planner.walkStraight(a, b, top);
  out.straight_free = walk.ok;
  out.min_clearance_m = walk.cause == "collision"
                            ? 0.0
                            : minClearance(world, body, walk.points_W, config.clearance_step_m,
                                           config.planner.resolution_m);
  if (walk.ok) {
    out.verdict = EdgeVerdict::kFree;
    out.planned = true;
    out.plan_ratio = 1.0;
    return out;
  }
  out.blocking_object = walk.object_id;
  // What is in the way: the object's label, else the kind of structure.
  out.blocking_label = labelOf(objects, walk.object_id);
  if (out.blocking_label.empty()) {
    if (walk.cause == "step") {
      out.blocking_label = "step (stairs or a ledge)";
    } else if (walk.cause == "no-floor") {
      out.blocking_label = "no floor";
    } else if (walk.object_id < 0) {
      out.blocking_label = structureKind(world, body, config.planner, a, b, top);
    }
  }
  // The seed of node-to-node plans in the embodied bridge (bridge/episode/runner.cpp), so that the
  // verdict is the plan a driven body would follow.
  const std::uint64_t seed =
      (static_cast<std::uint64_t>(from) << 32) ^ static_cast<std::uint64_t>(to);
  const PlanResult plan = planner.plan(a, b, seed);
  if (plan.status == PlanStatus::kPlanned) {
    out.planned = true;
    const double straight = (b - a).norm();
    out.plan_ratio = straight > 0.0 ? plan.length_m / straight : 1.0;
    out.verdict = plan.straight ? EdgeVerdict::kFree : EdgeVerdict::kDetour;
    return out;
  }
  if (walk.cause == "step") {
    out.verdict = EdgeVerdict::kStep;
  } else if (walk.cause == "no-floor") {
    const Eigen::Vector3d p = failingSample(walk, a, b, config.planner.resolution_m);
    const sim::SupportResult s = world.supportBelow(body, p.x(), p.y(), top, 4.0);
    out.verdict = s.steep_probes > 0 ? EdgeVerdict::kSlope : EdgeVerdict::kNoFloor;
  } else {
    out.verdict = EdgeVerdict::kBlocked;
    sim::BodySpec low = body;
    low.height_m = body.height_m - kHeadroomBandM;
    if (low.height_m > body.max_step_height_m + sim::kMinBodyBottomM) {
      low.camera_height_m = std::min(low.camera_height_m, low.height_m);
      const Planner low_planner(world, low, config.planner);
      if (low_planner.walkStraight(a, b, top).ok) out.verdict = EdgeVerdict::kHeadroom;
    }
  }
  return out;
}

GraphValidation validateGraph(const sim::CollisionWorld& world, const NavGraph& graph,
                              const sim::BodySpec& body, const ValidationConfig& config,
                              const std::vector<SceneObjectInfo>& objects) {
  GraphValidation out;
  out.scan = graph.scanId();
  out.robot = body.name;
  out.directed = config.directed;
  std::vector<std::pair<int, int>> pending;
  for (int i = 0; i < graph.size(); ++i) {
    for (int j : graph.neighbours(i)) {
      if (!config.directed && j < i) continue;
      out.lookup[{i, j}] = pending.size();
      pending.emplace_back(i, j);
    }
  }
  // The collision world, graph and planner queries are const and thread-safe; each worker takes
  // the next edge and writes only its own slot.
  out.edges.resize(pending.size());
  parallelFor(pending.size(), config.threads, [&](std::size_t k) {
    out.edges[k] =
        validateEdge(world, graph, body, pending[k].first, pending[k].second, config, objects);
    if (config.progress != nullptr) config.progress->tick();
  });
  return out;
}

PathValidation validatePath(const GraphValidation& edges, const NavGraph& graph,
                            const std::vector<std::string>& viewpoints) {
  PathValidation out;
  out.scan = graph.scanId();
  out.robot = edges.robot;
  std::vector<int> nodes;
  for (const auto& vp : viewpoints) {
    const auto ix = graph.find(vp);
    if (!ix || !graph.included(*ix)) {
      out.executable = false;
      out.reason = "unknown-viewpoint";
      out.first_failing_edge =
          (nodes.empty() ? std::string() : graph.viewpointId(nodes.back())) + "->" + vp;
      return out;
    }
    // Trajectories repeat a viewpoint while turning in place; those are not motions.
    if (nodes.empty() || nodes.back() != *ix) nodes.push_back(*ix);
  }
  for (std::size_t k = 1; k < nodes.size(); ++k) {
    const int a = nodes[k - 1];
    const int b = nodes[k];
    const EdgeValidation* e = edges.find(a, b);
    if (e == nullptr) {
      out.executable = false;
      out.reason = "not-adjacent";
    } else if (!edgeExecutable(e->verdict)) {
      out.executable = false;
      out.reason = edgeVerdictName(e->verdict);
    }
    if (!out.executable) {
      out.first_failing_edge = edgeName(graph, a, b);
      return out;
    }
  }
  return out;
}

std::vector<Trajectory> loadTrajectories(const std::string& path) {
  const std::string text = readFileText(path);
  std::vector<Trajectory> out;
  forEachNonBlankLine(text, [&](std::string_view line, int line_no) {
    const std::string where = "line " + std::to_string(line_no);
    Json j;
    try {
      j = Json::parse(line);
    } catch (const Json::parse_error& e) {
      throw InputError(path, where, "malformed JSON: " + jsonErrorMessage(e.what(), true));
    }
    const JsonCursor c(j, path, where);
    c.expectObject();
    Trajectory t;
    t.instr_id = c["instr_id"].asString();
    t.scan = c["scan"].asString();
    const JsonCursor samples = c["trajectory"];
    const std::size_t n = samples.arraySize();
    if (n == 0) samples.fail("expected at least one [t_s, x, y, z, heading_rad] sample");
    for (std::size_t i = 0; i < n; ++i) {
      const JsonCursor s = samples[i];
      if (s.arraySize() != 5) s.fail("expected [t_s, x, y, z, heading_rad]");
      t.t_s.push_back(s[0].asDouble());
      t.points_W.emplace_back(s[1].asDouble(), s[2].asDouble(), s[3].asDouble());
    }
    out.push_back(std::move(t));
  });
  if (out.empty()) throw InputError(path, "", "no trajectories in the file");
  return out;
}

TrajectoryValidation validateTrajectory(const sim::CollisionWorld& world, const sim::BodySpec& body,
                                        const Trajectory& trajectory,
                                        const std::vector<SceneObjectInfo>& objects) {
  NAVBRIDGE_CHECK(trajectory.t_s.size() == trajectory.points_W.size(),
                  "a trajectory needs one time per point");
  TrajectoryValidation out;
  out.instr_id = trajectory.instr_id;
  out.scan = trajectory.scan;
  out.robot = body.name;
  out.points = static_cast<int>(trajectory.points_W.size());
  for (const auto& p : trajectory.points_W) {
    const sim::CollisionCheck c = world.check(body, standingAt(p));
    if (c.colliding) out.max_penetration_m = std::max(out.max_penetration_m, c.penetration_m);
  }
  for (std::size_t i = 0; i + 1 < trajectory.points_W.size(); ++i) {
    const sim::SweepResult s = world.sweep(body, standingAt(trajectory.points_W[i]),
                                           standingAt(trajectory.points_W[i + 1]));
    if (!s.hit) continue;
    ++out.colliding_segments;
    if (!out.collision_free) continue;
    out.collision_free = false;
    out.first_collision_segment = static_cast<int>(i);
    out.first_collision_t_s =
        trajectory.t_s[i] + s.time_of_contact * (trajectory.t_s[i + 1] - trajectory.t_s[i]);
    out.first_contact_W = s.p_W;
    out.blocking_object = s.object_id;
    out.blocking_label = labelOf(objects, s.object_id);
  }
  if (trajectory.points_W.size() == 1 && out.max_penetration_m > 0.0) {
    out.collision_free = false;
    out.first_collision_segment = 0;
    out.colliding_segments = 1;
  }
  return out;
}

}  // namespace navbridge::bridge
