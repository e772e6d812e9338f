// The outputs of validation (bridge/run/validation.h): JSON lines, summary.json, the table and
// the PNGs of the verdicts.

#include "bridge/run/validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

// Output JSON keeps the documented key order.
using OJson = nlohmann::ordered_json;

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

void addPath(GroupStats& g, const PathValidation& p) {
  ++g.episodes;
  if (p.executable) {
    ++g.executable;
  } else {
    ++g.reasons[p.reason];
  }
}

std::map<std::string, GroupStats> groupStats(const RobotValidation& r) {
  std::map<std::string, GroupStats> out;
  for (const auto& p : r.paths) addPath(out[p.group], p);
  return out;
}

OJson groupJson(const GroupStats& g) {
  return {
      {"episodes", g.episodes},
      {"executable", g.executable},
      {"executable_share", g.episodes > 0 ? static_cast<double>(g.executable) / g.episodes : 0.0},
      {"reasons", g.reasons},
      {"reason_shares", shares(g.reasons, g.episodes)}};
}

// summary.json's by_scan: per scan its edges' verdict counts and its episodes' (the reference
// paths of episode files; predictions are in by_split only).
OJson byScanJson(const RobotValidation& r) {
  std::map<std::string, std::map<std::string, int>> counts;
  std::map<std::string, GroupStats> episodes;
  for (const auto& g : r.graphs) {
    auto& c = counts[g.scan];
    for (EdgeVerdict v : allEdgeVerdicts()) c.try_emplace(edgeVerdictName(v), 0);
    for (const auto& e : g.edges) ++c[edgeVerdictName(e.verdict)];
  }
  for (const auto& p : r.paths) {
    if (p.group != "predictions") addPath(episodes[p.scan], p);
  }
  OJson out = OJson::object();
  for (const auto& [scan, c] : counts) {
    int total = 0;
    int executable = 0;
    for (const auto& [k, n] : c) {
      total += n;
      if (k == "free" || k == "detour") executable += n;
    }
    OJson js = OJson::object();
    js["edges"] = {{"total", total},
                   {"counts", c},
                   {"executable_share", total > 0 ? static_cast<double>(executable) / total : 0.0}};
    auto it = episodes.find(scan);
    js["episodes"] = groupJson(it == episodes.end() ? GroupStats{} : it->second);
    out[scan] = std::move(js);
  }
  return out;
}

// summary.json's by_split: per split, then per scan, the paths' counts.
OJson bySplitJson(const RobotValidation& r) {
  std::map<std::string, std::map<std::string, GroupStats>> stats;
  for (const auto& p : r.paths) addPath(stats[p.split][p.scan], p);
  OJson out = OJson::object();
  for (const auto& [split, scans] : stats) {
    OJson js = OJson::object();
    for (const auto& [scan, g] : scans) js[scan] = groupJson(g);
    out[split] = std::move(js);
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
  j["split"] = path.split;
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
    for (const auto& [name, g] : groupStats(r)) groups[name] = groupJson(g);
    jr["episodes"] = groups;
    jr["by_scan"] = byScanJson(r);
    jr["by_split"] = bySplitJson(r);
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
