#include "bridge/authoring/worldgen/episode_sampler.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "sim/core/angles.h"
#include "sim/core/error.h"

namespace navbridge::bridge::worldgen {
namespace {

double pathLength(const NavGraph& g, const std::vector<int>& nodes) {
  double len = 0.0;
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k)
    len += g.straightDistance(nodes[k], nodes[k + 1]);
  return len;
}

double drawHeading(Rng& rng) {
  double h = std::round(rng.uniform(0.0, kTwoPi) * 1000.0) / 1000.0;
  if (h >= kTwoPi) h = 0.0;
  return h;
}

// The R2R goals of every start, computed on first use.
class R2rGoals {
 public:
  R2rGoals(const NavGraph& g, const SamplerConfig& c)
      : g_(g),
        c_(c),
        goals_(static_cast<std::size_t>(g.size())),
        done_(static_cast<std::size_t>(g.size()), 0) {}

  const std::vector<int>& of(int start) {
    auto& list = goals_[static_cast<std::size_t>(start)];
    if (done_[static_cast<std::size_t>(start)]) return list;
    done_[static_cast<std::size_t>(start)] = 1;
    for (int goal = 0; goal < g_.size(); ++goal) {
      if (goal == start || !g_.included(goal)) continue;
      const double d = g_.distance(start, goal);
      if (!(d >= c_.r2r_min_m && d <= c_.r2r_max_m)) continue;
      const int edges = static_cast<int>(g_.shortestPath(start, goal).size()) - 1;
      if (edges >= c_.r2r_min_edges && edges <= c_.r2r_max_edges) list.push_back(goal);
    }
    return list;
  }

 private:
  const NavGraph& g_;
  const SamplerConfig& c_;
  std::vector<std::vector<int>> goals_;
  std::vector<char> done_;
};

std::vector<int> joinPaths(const NavGraph& g, const std::vector<int>& stops) {
  std::vector<int> out{stops.front()};
  for (std::size_t k = 0; k + 1 < stops.size(); ++k) {
    const std::vector<int> leg = g.shortestPath(stops[k], stops[k + 1]);
    if (leg.empty()) return {};
    out.insert(out.end(), leg.begin() + 1, leg.end());
  }
  return out;
}

// The shortest open tour through the waypoints (all orders; the first best in lexicographic
// order of permutations), as a stop sequence.
std::vector<int> shortestTour(const NavGraph& g, std::vector<int> points) {
  std::sort(points.begin(), points.end());
  std::vector<int> best;
  double best_len = kInfDistance;
  do {
    double len = 0.0;
    for (std::size_t k = 0; k + 1 < points.size(); ++k) len += g.distance(points[k], points[k + 1]);
    if (len < best_len) {
      best_len = len;
      best = points;
    }
  } while (std::next_permutation(points.begin(), points.end()));
  return best;
}

}  // namespace

std::vector<SampledEpisode> sampleEpisodes(const NavGraph& graph,
                                           const std::vector<RoomInfo>& rooms,
                                           const std::vector<SceneObjectInfo>& objects,
                                           const SamplerConfig& config, std::uint64_t seed) {
  NAVBRIDGE_CHECK(config.count >= 0, "sampleEpisodes: negative count");
  std::vector<int> included;
  for (int i = 0; i < graph.size(); ++i) {
    if (graph.included(i)) included.push_back(i);
  }
  std::vector<SampledEpisode> out;
  if (included.size() < 2 || config.count == 0) return out;
  const InstructionWriter writer(graph, rooms, objects);
  Rng rng(seed);
  R2rGoals goals(graph, config);
  std::set<std::vector<int>> seen;
  const bool rxr = config.style == EpisodeStyle::kRxr;
  // R2R: there are only so many (start, goal) pairs; stop once all are taken.
  std::size_t r2r_pairs = 0;
  if (!rxr) {
    for (int start : included) r2r_pairs += goals.of(start).size();
  }
  const long long max_draws = static_cast<long long>(config.count) * config.attempts_per_episode;
  for (long long draw = 0; draw < max_draws && static_cast<int>(out.size()) < config.count;
       ++draw) {
    if (!rxr && out.size() >= r2r_pairs) break;
    std::vector<int> nodes;
    if (!rxr) {
      const int start = rng.pick(included);
      const std::vector<int>& candidates = goals.of(start);
      if (candidates.empty()) continue;
      nodes = graph.shortestPath(start, rng.pick(candidates));
    } else {
      if (static_cast<int>(included.size()) < config.rxr_waypoints) break;
      std::vector<int> points;
      while (static_cast<int>(points.size()) < config.rxr_waypoints) {
        const int p = rng.pick(included);
        if (std::find(points.begin(), points.end(), p) == points.end()) points.push_back(p);
      }
      std::vector<int> stops = shortestTour(graph, points);
      if (stops.empty()) continue;  // some waypoint unreachable
      if (rng.chance(0.5)) std::reverse(stops.begin(), stops.end());
      nodes = joinPaths(graph, stops);
      if (nodes.empty()) continue;
      if (static_cast<int>(nodes.size()) - 1 > config.rxr_max_steps) continue;
      if (pathLength(graph, nodes) > config.rxr_max_m) continue;
    }
    if (nodes.size() < 2 || !seen.insert(nodes).second) continue;
    SampledEpisode e;
    e.path_id = config.first_path_id + static_cast<std::int64_t>(out.size());
    e.nodes = nodes;
    e.heading_rad = drawHeading(rng);
    e.length_m = pathLength(graph, nodes);
    Rng words(mixSeed(seed ^ mixSeed(static_cast<std::uint64_t>(e.path_id))));
    if (writer.canDescribe()) {
      e.instructions = writer.writeSet(nodes, e.heading_rad, rxr ? 1 : 3, rxr, words);
    } else {
      e.instructions.assign(rxr ? 1 : 3, Instruction{});
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::string r2rJsonText(const std::vector<SampledEpisode>& episodes, const NavGraph& graph) {
  std::string text = "[";
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const SampledEpisode& e = episodes[i];
    nlohmann::ordered_json j;
    j["distance"] = std::round(e.length_m * 100.0) / 100.0;
    j["scan"] = graph.scanId();
    j["path_id"] = e.path_id;
    nlohmann::ordered_json path = nlohmann::ordered_json::array();
    for (int n : e.nodes) path.push_back(graph.viewpointId(n));
    j["path"] = path;
    j["heading"] = e.heading_rad;
    nlohmann::ordered_json instr = nlohmann::ordered_json::array();
    for (const Instruction& ins : e.instructions) instr.push_back(ins.text);
    j["instructions"] = instr;
    text += (i ? ",\n" : "\n") + j.dump();
  }
  text += "\n]\n";
  return text;
}

std::string rxrJsonText(const std::vector<SampledEpisode>& episodes, const NavGraph& graph,
                        const std::string& language) {
  std::string text = "[";
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const SampledEpisode& e = episodes[i];
    NAVBRIDGE_CHECK(!e.instructions.empty(), "rxrJsonText: an episode without instructions");
    nlohmann::ordered_json j;
    j["split"] = e.split;
    j["instruction_id"] = e.path_id;
    j["language"] = language;
    j["path_id"] = e.path_id;
    j["scan"] = graph.scanId();
    nlohmann::ordered_json path = nlohmann::ordered_json::array();
    for (int n : e.nodes) path.push_back(graph.viewpointId(n));
    j["path"] = path;
    j["heading"] = e.heading_rad;
    j["instruction"] = e.instructions.front().text;
    text += (i ? ",\n" : "\n") + j.dump();
  }
  text += "\n]\n";
  return text;
}

}  // namespace navbridge::bridge::worldgen
