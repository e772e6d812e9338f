#include "bridge/run/validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/pose.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

// Output JSON keeps the documented key order.
using OJson = nlohmann::ordered_json;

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

// Counts and shares of `counts` over `total`, as JSON objects.
OJson shares(const std::map<std::string, int>& counts, int total) {
  OJson out = OJson::object();
  for (const auto& [k, n] : counts) out[k] = total > 0 ? static_cast<double>(n) / total : 0.0;
  return out;
}

struct GroupStats {
  int episodes = 0;
  int executable = 0;
  std::map<std::string, int> reasons;
};

std::map<std::string, GroupStats> groupStats(const RobotValidation& r) {
  std::map<std::string, GroupStats> out;
  for (const auto& p : r.paths) {
    GroupStats& g = out[p.group];
    ++g.episodes;
    if (p.executable) {
      ++g.executable;
    } else {
      ++g.reasons[p.reason];
    }
  }
  return out;
}

std::map<std::string, int> verdictCounts(const RobotValidation& r, int* total) {
  std::map<std::string, int> counts;
  for (EdgeVerdict v : allEdgeVerdicts()) counts[edgeVerdictName(v)] = 0;
  *total = 0;
  for (const auto& g : r.graphs) {
    for (const auto& e : g.edges) {
      ++counts[edgeVerdictName(e.verdict)];
      ++*total;
    }
  }
  return counts;
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw InputError(path, "", "cannot write the file");
}

}  // namespace

std::array<std::uint8_t, 3> verdictColour(EdgeVerdict verdict) {
  switch (verdict) {
    case EdgeVerdict::kFree:
      return {40, 170, 60};
    case EdgeVerdict::kDetour:
      return {40, 110, 220};
    case EdgeVerdict::kBlocked:
      return {220, 30, 30};
    case EdgeVerdict::kHeadroom:
      return {240, 150, 20};
    case EdgeVerdict::kStep:
      return {150, 60, 200};
    case EdgeVerdict::kSlope:
      return {150, 100, 40};
    case EdgeVerdict::kNoFloor:
      return {128, 128, 128};
  }
  return {0, 0, 0};
}

void writeGraphPng(const GraphValidation& result, const NavGraph& graph, const std::string& path) {
  Eigen::AlignedBox2d box;
  for (int i = 0; i < graph.size(); ++i) {
    if (graph.included(i)) box.extend(graph.floorPoint(i).head<2>());
  }
  if (box.isEmpty()) box.extend(Eigen::Vector2d::Zero());
  box.min() -= Eigen::Vector2d::Constant(1.0);
  box.max() += Eigen::Vector2d::Constant(1.0);
  const Eigen::Vector2d extent = box.sizes();
  const double px_per_m = std::min(50.0, 1600.0 / extent.maxCoeff());
  const int width = std::max(1, static_cast<int>(std::ceil(extent.x() * px_per_m)));
  const int height = std::max(1, static_cast<int>(std::ceil(extent.y() * px_per_m)));
  std::vector<std::uint8_t> rgb(
      3 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 255);
  auto pixel = [&](const Eigen::Vector3d& p_W) {
    return Eigen::Vector2d((p_W.x() - box.min().x()) * px_per_m,
                           (box.max().y() - p_W.y()) * px_per_m);
  };
  auto dot = [&](const Eigen::Vector2d& c, int half, const std::array<std::uint8_t, 3>& colour) {
    const int cx = static_cast<int>(std::floor(c.x()));
    const int cy = static_cast<int>(std::floor(c.y()));
    for (int y = std::max(0, cy - half); y <= std::min(height - 1, cy + half); ++y) {
      for (int x = std::max(0, cx - half); x <= std::min(width - 1, cx + half); ++x) {
        const std::size_t at = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                                    static_cast<std::size_t>(x));
        rgb[at] = colour[0];
        rgb[at + 1] = colour[1];
        rgb[at + 2] = colour[2];
      }
    }
  };
  // Executable edges first, so that failing ones stay visible where edges cross.
  for (const bool executable : {true, false}) {
    for (const auto& e : result.edges) {
      if (edgeExecutable(e.verdict) != executable) continue;
      const Eigen::Vector2d a = pixel(graph.floorPoint(e.from));
      const Eigen::Vector2d b = pixel(graph.floorPoint(e.to));
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm())));
      for (int k = 0; k <= n; ++k)
        dot(a + (b - a) * (static_cast<double>(k) / n), 1, verdictColour(e.verdict));
    }
  }
  for (int i = 0; i < graph.size(); ++i) {
    if (graph.included(i)) dot(pixel(graph.floorPoint(i)), 3, {0, 0, 0});
  }
  // OpenCV writes BGR.
  cv::Mat image(height, width, CV_8UC3, rgb.data());
  cv::cvtColor(image, image, cv::COLOR_RGB2BGR);
  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw InputError(path, "", std::string("cannot write the PNG: ") + e.what());
  }
  if (!written) throw InputError(path, "", "cannot write the PNG");
}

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
  out.blocking_label = labelOf(objects, walk.object_id);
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
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t k = next++; k < pending.size(); k = next++) {
      out.edges[k] =
          validateEdge(world, graph, body, pending[k].first, pending[k].second, config, objects);
      if (config.progress != nullptr) config.progress->tick();
    }
  };
  unsigned n = config.threads ? config.threads : std::max(1u, std::thread::hardware_concurrency());
  n = static_cast<unsigned>(std::min<std::size_t>(n, std::max<std::size_t>(pending.size(), 1)));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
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
  std::size_t start = 0;
  int line_no = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = "line " + std::to_string(line_no);
    Json j;
    try {
      j = Json::parse(line);
    } catch (const Json::parse_error& e) {
      throw InputError(path, where, std::string("malformed JSON: ") + e.what());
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
  }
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

std::string trajectoryValidationJson(const TrajectoryValidation& t) {
  OJson j = OJson::object();
  j["instr_id"] = t.instr_id;
  j["scan"] = t.scan;
  j["robot"] = t.robot;
  j["points"] = t.points;
  j["collision_free"] = t.collision_free;
  const bool hit = !t.collision_free;
  j["first_collision_segment"] = hit ? OJson(t.first_collision_segment) : OJson(nullptr);
  j["first_collision_t_s"] = hit ? OJson(t.first_collision_t_s) : OJson(nullptr);
  j["first_contact"] =
      hit ? OJson::array({t.first_contact_W.x(), t.first_contact_W.y(), t.first_contact_W.z()})
          : OJson(nullptr);
  j["blocking_object"] = hit && t.blocking_object >= 0 ? OJson(t.blocking_object) : OJson(nullptr);
  j["blocking_label"] = hit && !t.blocking_label.empty() ? OJson(t.blocking_label) : OJson(nullptr);
  j["colliding_segments"] = t.colliding_segments;
  j["max_penetration_m"] = t.max_penetration_m;
  return j.dump();
}

std::string edgeValidationJson(const GraphValidation& graph_result, const NavGraph& graph,
                               const EdgeValidation& edge) {
  OJson j = OJson::object();
  j["scan"] = graph_result.scan;
  j["from"] = graph.viewpointId(edge.from);
  j["to"] = graph.viewpointId(edge.to);
  j["robot"] = graph_result.robot;
  j["verdict"] = edgeVerdictName(edge.verdict);
  j["straight_free"] = edge.straight_free;
  j["min_clearance_m"] = edge.min_clearance_m;
  j["plan_ratio"] = edge.planned ? OJson(edge.plan_ratio) : OJson(nullptr);
  j["blocking_object"] = edge.blocking_object >= 0 ? OJson(edge.blocking_object) : OJson(nullptr);
  j["blocking_label"] = edge.blocking_label.empty() ? OJson(nullptr) : OJson(edge.blocking_label);
  return j.dump();
}

std::string pathValidationJson(const PathValidation& path) {
  OJson j = OJson::object();
  j["instr_id"] = path.instr_id;
  j["scan"] = path.scan;
  j["robot"] = path.robot;
  j["group"] = path.group;
  j["executable"] = path.executable;
  j["first_failing_edge"] = path.executable ? OJson(nullptr) : OJson(path.first_failing_edge);
  j["reason"] = path.executable ? OJson(nullptr) : OJson(path.reason);
  return j.dump();
}

std::string validationSummaryJson(const std::vector<RobotValidation>& robots) {
  OJson out = OJson::object();
  out["robots"] = OJson::object();
  for (const auto& r : robots) {
    int total = 0;
    const auto counts = verdictCounts(r, &total);
    int executable = 0;
    for (const auto& [k, n] : counts) {
      if (k == "free" || k == "detour") executable += n;
    }
    OJson jr = OJson::object();
    jr["edges"] = {{"total", total},
                   {"counts", counts},
                   {"shares", shares(counts, total)},
                   {"executable_share", total > 0 ? static_cast<double>(executable) / total : 0.0}};
    OJson groups = OJson::object();
    for (const auto& [name, g] : groupStats(r)) {
      groups[name] = {{"episodes", g.episodes},
                      {"executable", g.executable},
                      {"executable_share",
                       g.episodes > 0 ? static_cast<double>(g.executable) / g.episodes : 0.0},
                      {"reasons", g.reasons},
                      {"reason_shares", shares(g.reasons, g.episodes)}};
    }
    jr["episodes"] = groups;
    if (!r.trajectories.empty()) {
      int free = 0;
      for (const auto& t : r.trajectories) free += t.collision_free ? 1 : 0;
      const int n = static_cast<int>(r.trajectories.size());
      jr["trajectories"] = {{"trajectories", n},
                            {"collision_free", free},
                            {"collision_free_share", static_cast<double>(free) / n}};
    }
    out["robots"][r.robot] = jr;
  }
  return out.dump(2) + "\n";
}

std::string validationTable(const std::vector<RobotValidation>& robots) {
  std::string out = fmt::format("{:<32}", "edges (share)");
  for (const auto& r : robots) out += fmt::format(" {:>12}", r.robot);
  out += "\n";
  std::vector<std::map<std::string, int>> counts;
  std::vector<int> totals;
  std::vector<std::map<std::string, GroupStats>> groups;
  std::set<std::string> group_names;
  for (const auto& r : robots) {
    int total = 0;
    counts.push_back(verdictCounts(r, &total));
    totals.push_back(total);
    groups.push_back(groupStats(r));
    for (const auto& [name, g] : groups.back()) group_names.insert(name);
  }
  out += fmt::format("{:<32}", "  count");
  for (int t : totals) out += fmt::format(" {:>12}", t);
  out += "\n";
  for (EdgeVerdict v : allEdgeVerdicts()) {
    out += fmt::format("{:<32}", std::string("  ") + edgeVerdictName(v));
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const int n = counts[i].at(edgeVerdictName(v));
      out += fmt::format(" {:>12.4f}", totals[i] > 0 ? static_cast<double>(n) / totals[i] : 0.0);
    }
    out += "\n";
  }
  if (!group_names.empty()) out += "episodes (executable share)\n";
  for (const auto& name : group_names) {
    out += fmt::format("{:<32}", "  " + name);
    for (const auto& g : groups) {
      auto it = g.find(name);
      if (it == g.end() || it->second.episodes == 0) {
        out += fmt::format(" {:>12}", "-");
      } else {
        out += fmt::format(" {:>12.4f}",
                           static_cast<double>(it->second.executable) / it->second.episodes);
      }
    }
    out += "\n";
  }
  const bool any_trajectories = std::any_of(robots.begin(), robots.end(),
                                            [](const auto& r) { return !r.trajectories.empty(); });
  if (any_trajectories) {
    out += fmt::format("{:<32}", "trajectories (collision-free)");
    for (const auto& r : robots) {
      int free = 0;
      for (const auto& t : r.trajectories) free += t.collision_free ? 1 : 0;
      out += r.trajectories.empty()
                 ? fmt::format(" {:>12}", "-")
                 : fmt::format(" {:>12.4f}", static_cast<double>(free) /
                                                 static_cast<double>(r.trajectories.size()));
    }
    out += "\n";
  }
  return out;
}

void writeValidation(const std::vector<RobotValidation>& robots, const NavGraphSet& graphs,
                     const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir, "", "cannot create the output folder: " + ec.message());
  auto write = [&](const std::string& name, const std::string& text) {
    writeFile((fs::path(out_dir) / name).string(), text);
  };
  std::string edges;
  std::string paths;
  std::string trajectories;
  bool any_trajectories = false;
  for (const auto& r : robots) {
    for (const auto& t : r.trajectories) {
      trajectories += trajectoryValidationJson(t) + "\n";
      any_trajectories = true;
    }
    for (const auto& g : r.graphs) {
      const NavGraph& graph = graphs.scan(g.scan);
      for (const auto& e : g.edges) edges += edgeValidationJson(g, graph, e) + "\n";
    }
    for (const auto& p : r.paths) paths += pathValidationJson(p) + "\n";
  }
  write("edges.jsonl", edges);
  write("episodes.jsonl", paths);
  if (any_trajectories) write("trajectories.jsonl", trajectories);
  for (const auto& r : robots) {
    for (const auto& g : r.graphs)
      writeGraphPng(g, graphs.scan(g.scan),
                    (fs::path(out_dir) / (g.scan + "_" + r.robot + ".png")).string());
  }
  write("summary.json", validationSummaryJson(robots));
}

}  // namespace navbridge::bridge
