#include "bridge/report/map.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

MapOptions MapOptions::fromBody(const sim::BodySpec& body) {
  MapOptions o;
  o.slice_bottom_m = std::max(0.02, body.max_step_height_m);
  o.slice_top_m = body.height_m;
  return o;
}

std::vector<MapLevel> worldLevels(const World& world) {
  std::vector<MapLevel> out;
  if (!world.rooms.empty()) {
    std::map<int, double> floors;
    for (const auto& r : world.rooms) floors.emplace(r.floor, r.floor_z);
    for (const auto& [index, z] : floors) out.push_back({index, z});
  } else {
    const NavGraph& g = *world.graph;
    std::vector<double> z;
    for (int i = 0; i < g.size(); ++i) {
      if (g.included(i)) z.push_back(g.floorPoint(i).z());
    }
    std::sort(z.begin(), z.end());
    const std::size_t min_nodes = std::max<std::size_t>(3, z.size() / 20);
    std::size_t begin = 0;
    for (std::size_t i = 1; i <= z.size(); ++i) {
      if (i == z.size() || z[i] - z[i - 1] > 0.5) {
        if (i - begin >= min_nodes) {
          out.push_back({static_cast<int>(out.size()), z[begin + (i - begin) / 2]});
        }
        begin = i;
      }
    }
    if (out.empty()) {
      out.push_back({0, z.empty() ? (world.scene ? world.scene->bounds.min().z() : 0.0) : z[0]});
    }
  }
  std::sort(out.begin(), out.end(),
            [](const MapLevel& a, const MapLevel& b) { return a.floor_z < b.floor_z; });
  return out;
}

MapEpisode mapEpisode(const EpisodeRecord& r) {
  MapEpisode e;
  e.instr_id = r.instr_id;
  e.scan = r.scan;
  e.reference_path = r.reference_path;
  e.discrete_path = r.discrete_path;
  std::vector<double> times;
  for (const PoseSample& p : r.trajectory) {
    e.trajectory_W.push_back(p.p_W);
    times.push_back(p.t_s);
  }
  // The sample recorded at time t: the last one at or before it.
  const auto sample_at = [&](double t) {
    const auto it = std::upper_bound(times.begin(), times.end(), t + 1e-6);
    const std::size_t k =
        it == times.begin() ? 0 : static_cast<std::size_t>(it - times.begin()) - 1;
    return e.trajectory_W[k];
  };
  double t_end = 0.0;
  for (const ActionRecord& a : r.actions) {
    if (!a.planned_path.empty()) e.planned_paths.push_back(a.planned_path);
    const double t_start = t_end;
    t_end += a.sim_time_s;
    if (a.outcome != ActionOutcome::kReached && !times.empty()) {
      e.failed_moves.push_back(
          {a.target, sample_at(t_start), std::string(actionOutcomeName(a.outcome)), a.reason});
    }
    if (a.off_graph && !times.empty()) e.off_graph_W.push_back(sample_at(t_end));
  }
  e.contacts = r.contact_points;
  const auto num = [](double v) {
    return std::isfinite(v) ? fmt::format("{:.3g}", v) : std::string("-");
  };
  e.summary.push_back("end: " + std::string(episodeEndName(r.end)));
  if (!r.first_failure.empty()) e.summary.push_back("first failure: " + r.first_failure);
  e.summary.push_back("success: discrete " + num(r.discrete.success) + ", continuous " +
                      num(r.continuous.success));
  e.summary.push_back("nav. error: discrete " + num(r.discrete.navigation_error) + " m,");
  // Which distance the continuous NE is (docs/eval.md), where it can read as a near miss.
  e.summary.push_back("    continuous " + num(r.continuous.navigation_error) + " m" +
                      (r.continuous.navigation_error_euclidean ? " (straight" : ""));
  if (r.continuous.navigation_error_euclidean)
    e.summary.push_back("    line: no path for the body)");
  // Long texts wrapped to the legend's width.
  const auto wrapped = [&](const std::string& first, const std::string& text) {
    constexpr std::size_t kWidth = 30;
    std::string line = first;
    std::size_t pos = 0;
    const std::string one_line = text.substr(0, text.find('\n'));
    for (int lines = 0; pos < one_line.size() && lines < 3; ++lines) {
      const std::size_t room = kWidth > line.size() ? kWidth - line.size() : 8;
      line += one_line.substr(pos, room);
      pos += room;
      e.summary.push_back(line);
      line = "    ";
    }
    if (pos < one_line.size()) e.summary.back() += "...";
  };
  if (r.end == EpisodeEnd::kError) {
    e.summary.push_back("errored, scored as a failure:");
    wrapped("    ", r.error);
  }
  if (!r.stop_reason.empty()) wrapped("stop: ", r.stop_reason);
  e.summary.push_back(fmt::format("contacts: {}", r.contacts));
  return e;
}

Eigen::AlignedBox2d episodeBounds(const MapEpisode& e, const NavGraph& graph,
                                  double success_radius_m) {
  Eigen::AlignedBox2d box;
  const auto node = [&](const std::string& id) {
    const auto ix = graph.find(id);
    if (!ix) throw InputError(e.instr_id, "", "viewpoint " + id + " is not in the graph");
    return Eigen::Vector2d(graph.floorPoint(*ix).head<2>());
  };
  for (const auto& id : e.reference_path) box.extend(node(id));
  for (const auto& id : e.discrete_path) box.extend(node(id));
  for (const auto& p : e.trajectory_W) box.extend(p.head<2>());
  for (const auto& plan : e.planned_paths) {
    for (const auto& p : plan) box.extend(p.head<2>());
  }
  for (const auto& f : e.failed_moves) {
    box.extend(f.from_W.head<2>());
    box.extend(node(f.target));
  }
  for (const auto& c : e.contacts) box.extend(c.p_W.head<2>());
  for (const auto& p : e.off_graph_W) box.extend(p.head<2>());
  if (!e.reference_path.empty()) {
    const Eigen::Vector2d goal = node(e.reference_path.back());
    box.extend(goal - Eigen::Vector2d::Constant(success_radius_m));
    box.extend(goal + Eigen::Vector2d::Constant(success_radius_m));
  }
  return box;
}

bool autoCrop(const Eigen::AlignedBox2d& full_W, const Eigen::AlignedBox2d& episode_W,
              double margin_m) {
  if (episode_W.isEmpty() || full_W.isEmpty()) return false;
  const Eigen::Vector2d m = Eigen::Vector2d::Constant(2.0 * margin_m);
  const Eigen::Vector2d full = full_W.sizes() + m;
  const Eigen::Vector2d cropped = episode_W.sizes() + m;
  return (full.array() > MapOptions::kAutoCropRatio * cropped.array()).any();
}

Eigen::AlignedBox2d worldBounds(const World& world) {
  Eigen::AlignedBox2d box;
  if (world.scene) {
    const auto& b = world.scene->bounds;
    box = Eigen::AlignedBox2d(b.min().head<2>(), b.max().head<2>());
  }
  const NavGraph& g = *world.graph;
  for (int i = 0; i < g.size(); ++i) {
    if (g.included(i)) box.extend(g.floorPoint(i).head<2>());
  }
  return box;
}

MapEpisode parseMapEpisode(const std::string& json_line, const std::string& source) {
  return mapEpisode(recordFromJson(json_line, source));
}

MapEpisode loadMapEpisode(const std::string& episodes_jsonl, const std::string& instr_id) {
  const std::string text = readFileText(episodes_jsonl);
  const std::string key = "\"instr_id\":" + Json(instr_id).dump();
  std::optional<MapEpisode> found;
  forEachNonBlankLine(text, [&](std::string_view line, int line_no) {
    if (found || line.find(key) == std::string_view::npos) return;
    MapEpisode e =
        parseMapEpisode(std::string(line), episodes_jsonl + ": line " + std::to_string(line_no));
    if (e.instr_id == instr_id) found = std::move(e);
  });
  if (!found) throw InputError(episodes_jsonl, "", "no episode with instr_id " + instr_id);
  return std::move(*found);
}

}  // namespace navbridge::bridge
