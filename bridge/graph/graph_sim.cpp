#include "bridge/graph/graph_sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "sim/core/angles.h"
#include "sim/core/error.h"

namespace navbridge::bridge {
namespace {

// MatterSim's discretized grid: 12 headings, elevations -30, 0, +30 degrees.
constexpr int kHeadingCount = 12;
constexpr double kHeadingIncrement = kTwoPi / kHeadingCount;
constexpr double kElevationIncrement = kPi / 6.0;

bool elevationLimitsValid(double min_rad, double max_rad) {
  // Written as MatterSim tests it; NaN fails every comparison and is refused.
  return min_rad < 0.0 && min_rad > -kPi / 2.0 && max_rad > 0.0 && max_rad < kPi / 2.0;
}

void checkCamera(const char* source, int width_px, int height_px, double vfov_rad) {
  if (width_px <= 0) {
    throw InputError(source, "camera_width_px", fmt::format("must be > 0, got {}", width_px));
  }
  if (height_px <= 0) {
    throw InputError(source, "camera_height_px", fmt::format("must be > 0, got {}", height_px));
  }
  if (!std::isfinite(vfov_rad) || vfov_rad <= 0.0) {
    throw InputError(source, "vfov_rad",
                     fmt::format("must be a finite number of radians > 0, got {}", vfov_rad));
  }
}

void checkFinite(const char* method, const char* argument, std::size_t agent, double value) {
  if (!std::isfinite(value)) {
    throw InputError(method, fmt::format("{}[{}]", argument, agent),
                     fmt::format("expected a finite angle in radians, got {}", value));
  }
}

int maxDegree(const NavGraph& graph) {
  std::size_t most = 0;
  for (int i = 0; i < graph.size(); ++i) most = std::max(most, graph.neighbours(i).size());
  return static_cast<int>(most);
}

}  // namespace

bool GraphSimConfig::setElevationLimits(double min_rad, double max_rad) {
  if (!elevationLimitsValid(min_rad, max_rad)) return false;
  min_elevation_rad = min_rad;
  max_elevation_rad = max_rad;
  return true;
}

const std::string& ViewPoint::viewpointId() const {
  static const std::string kNone;
  return viewpoint_id ? *viewpoint_id : kNone;
}

GraphSim::GraphSim(const NavGraphSet& graphs, GraphSimConfig config)
    : graphs_(graphs), config_(config) {
  if (config_.batch_size < 1) {
    throw InputError("GraphSimConfig", "batch_size",
                     fmt::format("must be >= 1, got {}", config_.batch_size));
  }
  checkCamera("GraphSimConfig", config_.camera_width_px, config_.camera_height_px,
              config_.vfov_rad);
  if (!elevationLimitsValid(config_.min_elevation_rad, config_.max_elevation_rad)) {
    throw InputError("GraphSimConfig", "min_elevation_rad, max_elevation_rad",
                     fmt::format("expected -pi/2 < min < 0 < max < pi/2, got [{}, {}]",
                                 config_.min_elevation_rad, config_.max_elevation_rad));
  }
  const auto n = static_cast<std::size_t>(config_.batch_size);
  states_.resize(n);
  agent_graphs_.assign(n, nullptr);
  sort_keys_.resize(n);
  // MatterSim seeds its (process-wide) NavGraph engine with the int seed; the conversion to the
  // engine's unsigned result_type is the same one it makes implicitly.
  viewpoint_engine_.seed(static_cast<std::default_random_engine::result_type>(config_.seed));
}

bool GraphSim::setElevationLimits(double min_rad, double max_rad) {
  return config_.setElevationLimits(min_rad, max_rad);
}

void GraphSim::setCameraResolution(int width_px, int height_px) {
  checkCamera("setCameraResolution", width_px, height_px, config_.vfov_rad);
  config_.camera_width_px = width_px;
  config_.camera_height_px = height_px;
}

void GraphSim::setCameraVFOV(double vfov_rad) {
  checkCamera("setCameraVFOV", config_.camera_width_px, config_.camera_height_px, vfov_rad);
  config_.vfov_rad = vfov_rad;
}

void GraphSim::checkBatchSize(const char* method, const char* argument, std::size_t size) const {
  if (size != states_.size()) {
    throw InputError(method, argument,
                     fmt::format("expected {} entries (one per agent, the batch size), got {}",
                                 states_.size(), size));
  }
}

const NavGraph& GraphSim::graphOf(const char* method, const std::vector<std::string>& scanIds,
                                  std::size_t agent) const {
  const NavGraph* graph = graphs_.find(scanIds[agent]);
  if (!graph) {
    throw InputError(
        method, fmt::format("scanIds[{}]", agent),
        fmt::format("unknown scan \"{}\" ({} scans loaded{})", scanIds[agent], graphs_.size(),
                    graphs_.directory().empty() ? "" : " from " + graphs_.directory()));
  }
  return *graph;
}

void GraphSim::newEpisode(const std::vector<std::string>& scanIds,
                          const std::vector<std::string>& viewpointIds,
                          const std::vector<double>& headings,
                          const std::vector<double>& elevations) {
  static constexpr const char* kMethod = "newEpisode";
  checkBatchSize(kMethod, "scanIds", scanIds.size());
  checkBatchSize(kMethod, "viewpointIds", viewpointIds.size());
  checkBatchSize(kMethod, "headings", headings.size());
  checkBatchSize(kMethod, "elevations", elevations.size());
  std::vector<std::pair<const NavGraph*, int>> starts(states_.size());
  for (std::size_t a = 0; a < states_.size(); ++a) {
    const NavGraph& graph = graphOf(kMethod, scanIds, a);
    const std::string& id = viewpointIds[a];
    const auto ix = graph.find(id);
    if (!ix) {
      throw InputError(kMethod, fmt::format("viewpointIds[{}]", a),
                       fmt::format("Could not find viewpointId: {}, is viewpoint id valid? "
                                   "(scan {})",
                                   id, graph.scanId()));
    }
    if (!graph.included(*ix)) {
      throw InputError(kMethod, fmt::format("viewpointIds[{}]", a),
                       fmt::format("ViewpointId: {}, is excluded from the connectivity graph "
                                   "(scan {})",
                                   id, graph.scanId()));
    }
    checkFinite(kMethod, "headings", a, headings[a]);
    checkFinite(kMethod, "elevations", a, elevations[a]);
    starts[a] = {&graph, *ix};
  }
  for (std::size_t a = 0; a < states_.size(); ++a) {
    startAgent(a, *starts[a].first, starts[a].second, headings[a], elevations[a]);
  }
}

void GraphSim::newRandomEpisode(const std::vector<std::string>& scanIds) {
  static constexpr const char* kMethod = "newRandomEpisode";
  checkBatchSize(kMethod, "scanIds", scanIds.size());
  std::vector<const NavGraph*> graphs(states_.size());
  for (std::size_t a = 0; a < states_.size(); ++a) {
    graphs[a] = &graphOf(kMethod, scanIds, a);
    if (graphs[a]->includedCount() == 0) {
      throw InputError(kMethod, fmt::format("scanIds[{}]", a),
                       fmt::format("scan {} has no included viewpoints", scanIds[a]));
    }
  }
  // Literally MatterSim's draws: the viewpoint engine persists (seeded once), the heading engine
  // is default-constructed on every call.
  std::default_random_engine heading_engine;
  std::uniform_real_distribution<double> heading_dist(0.0, kTwoPi);
  std::vector<int> starts(states_.size());
  std::vector<double> headings(states_.size());
  for (std::size_t a = 0; a < states_.size(); ++a) {
    starts[a] = drawStart(*graphs[a]);
    headings[a] = heading_dist(heading_engine);
  }
  for (std::size_t a = 0; a < states_.size(); ++a) {
    startAgent(a, *graphs[a], starts[a], headings[a], 0.0);
  }
}

int GraphSim::drawStart(const NavGraph& graph) {
  std::uniform_int_distribution<int> node_dist(0, graph.size() - 1);
  int ix = node_dist(viewpoint_engine_);
  while (!graph.included(ix)) {
    if (++ix >= graph.size()) ix = 0;
  }
  return ix;
}

std::string GraphSim::drawRandomViewpoint(const std::string& scanId) {
  static constexpr const char* kMethod = "newEpisode";
  const NavGraph& graph = graphOf(kMethod, {scanId}, 0);
  if (graph.includedCount() == 0) {
    throw InputError(kMethod, "scanId", fmt::format("scan {} has no included viewpoints", scanId));
  }
  return graph.viewpointId(drawStart(graph));
}

void GraphSim::startAgent(std::size_t agent, const NavGraph& graph, int ix, double heading,
                          double elevation) {
  SimState& state = states_[agent];
  state.step = 0;
  state.scanId = graph.scanId();
  setViewAngles(config_, state, heading, elevation);
  const Eigen::Vector3f& p = graph.positionF(ix);
  state.location = ViewPoint{&graph.viewpointId(ix), ix, p.x(), p.y(), p.z(), 0.0, 0.0, 0.0};
  agent_graphs_[agent] = &graph;
  // Size the candidate buffers for the busiest node of the scan, so makeAction never allocates.
  const auto capacity = static_cast<std::size_t>(1 + maxDegree(graph));
  state.navigableLocations.reserve(capacity);
  sort_keys_[agent].reserve(capacity);
  populateNavigable(config_, graph, p, state, sort_keys_[agent]);
}

void GraphSim::makeAction(const std::vector<int>& indices, const std::vector<double>& headingDeltas,
                          const std::vector<double>& elevationDeltas) {
  static constexpr const char* kMethod = "makeAction";
  if (agent_graphs_.front() == nullptr) {
    throw InputError(kMethod, "", "newEpisode must be called before makeAction");
  }
  checkBatchSize(kMethod, "indices", indices.size());
  checkBatchSize(kMethod, "headingDeltas", headingDeltas.size());
  checkBatchSize(kMethod, "elevationDeltas", elevationDeltas.size());
  const std::size_t n = states_.size();
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t count = states_[a].navigableLocations.size();
    if (indices[a] < 0 || static_cast<std::size_t>(indices[a]) >= count) {
      throw InputError(kMethod, fmt::format("indices[{}]", a),
                       fmt::format("Invalid action index: {} in environment {} of {}; it has {} "
                                   "navigable locations (0 = stay)",
                                   indices[a], a, n, count));
    }
    checkFinite(kMethod, "headingDeltas", a, headingDeltas[a]);
    checkFinite(kMethod, "elevationDeltas", a, elevationDeltas[a]);
  }
  for (std::size_t a = 0; a < n; ++a) {
    SimState& state = states_[a];
    state.location = state.navigableLocations[static_cast<std::size_t>(indices[a])];
    state.location.rel_heading = 0.0;
    state.location.rel_elevation = 0.0;
    state.location.rel_distance = 0.0;
    state.step += 1;
    double dh = headingDeltas[a];
    double de = elevationDeltas[a];
    if (config_.discretized_views) {
      if (dh > 0.0) dh = kHeadingIncrement;
      if (dh < 0.0) dh = -kHeadingIncrement;
      if (de > 0.0) de = kElevationIncrement;
      if (de < 0.0) de = -kElevationIncrement;
    }
    setViewAngles(config_, state, state.heading + dh, state.elevation + de);
    populateNavigable(config_, *agent_graphs_[a], agent_graphs_[a]->positionF(state.location.ix),
                      state, sort_keys_[a]);
  }
}

void setViewAngles(const GraphSimConfig& config, SimState& state, double heading_rad,
                   double elevation_rad) {
  // MatterSim: fmod, then add 2*pi while negative. wrapTwoPi also folds the one rounding case
  // where that yields exactly 2*pi back to 0, keeping the heading in [0, 2*pi).
  state.heading = wrapTwoPi(heading_rad);
  if (config.discretized_views) {
    int heading_step = static_cast<int>(std::lround(state.heading / kHeadingIncrement));
    if (heading_step == kHeadingCount) heading_step = 0;
    state.heading = heading_step * kHeadingIncrement;
    // Snapped to the 3 levels; the elevation limits do not apply.
    if (elevation_rad < -kElevationIncrement / 2.0) {
      state.elevation = -kElevationIncrement;
      state.viewIndex = heading_step;
    } else if (elevation_rad > kElevationIncrement / 2.0) {
      state.elevation = kElevationIncrement;
      state.viewIndex = heading_step + 2 * kHeadingCount;
    } else {
      state.elevation = 0.0;
      state.viewIndex = heading_step + kHeadingCount;
    }
  } else {
    state.elevation =
        std::max(std::min(elevation_rad, config.max_elevation_rad), config.min_elevation_rad);
  }
}

namespace {

// MatterSim's rel_* of a target at offset t = (tx, ty, tz) from the camera, whose horizontal
// direction is (ux, uy), looking at `elevation`.
inline void relativeAngles(float tx, float ty, float tz, float ux, float uy, double elevation,
                           double& rel_heading, double& rel_elevation, double& rel_distance) {
  const float horizontal2 = tx * tx + ty * ty;
  // A zero horizontal offset gives atan2(+-0, +-0): finite, no NaN.
  const float cross = tx * uy - ty * ux;
  const float dot = tx * ux + ty * uy;
  // MatterSim's atan2 of these two float expressions is the float overload: rel_heading is a
  // float32 value (rel_elevation's atan2 has a double argument and is double).
  rel_heading = static_cast<double>(std::atan2(cross, dot));
  rel_elevation =
      std::atan2(static_cast<double>(tz), static_cast<double>(std::sqrt(horizontal2))) - elevation;
  rel_distance = static_cast<double>(std::sqrt(horizontal2 + tz * tz));
}

}  // namespace

void remeasureNavigable(const NavGraph& graph, const Eigen::Vector3f& camera_W, SimState& state) {
  const double adjusted_heading = kPi / 2.0 - state.heading;
  const float ux = static_cast<float>(std::cos(adjusted_heading));
  const float uy = static_cast<float>(std::sin(adjusted_heading));
  for (std::size_t k = 1; k < state.navigableLocations.size(); ++k) {
    ViewPoint& v = state.navigableLocations[k];
    const Eigen::Vector3f& p = graph.positionF(v.ix);
    relativeAngles(p.x() - camera_W.x(), p.y() - camera_W.y(), p.z() - camera_W.z(), ux, uy,
                   state.elevation, v.rel_heading, v.rel_elevation, v.rel_distance);
  }
}

// Mirrors MatterSim's populateNavigable, including its precision: positions and the direction
// arithmetic are float32 (glm::vec3), rel_heading is a float32 atan2, the other angles and the
// cosine threshold double.
void populateNavigable(const GraphSimConfig& config, const NavGraph& graph,
                       const Eigen::Vector3f& camera_W, SimState& state, std::vector<double>& keys,
                       std::vector<int>* candidate_of) {
  std::vector<ViewPoint>& nav = state.navigableLocations;
  nav.clear();
  keys.clear();
  nav.push_back(state.location);
  keys.push_back(0.0);
  if (candidate_of) candidate_of->assign(1, -1);

  const double adjusted_heading = kPi / 2.0 - state.heading;
  const float ux = static_cast<float>(std::cos(adjusted_heading));
  const float uy = static_cast<float>(std::sin(adjusted_heading));
  const double cos_half_hfov =
      std::cos(config.vfov_rad * config.camera_width_px / config.camera_height_px / 2.0);
  const bool restricted = config.restricted_navigation;

  const IndexRange neighbours = graph.neighbours(state.location.ix);
  for (std::size_t k = 0; k < neighbours.size(); ++k) {
    const int i = neighbours[k];
    const Eigen::Vector3f& p_i = graph.positionF(i);
    const float tx = p_i.x() - camera_W.x();
    const float ty = p_i.y() - camera_W.y();
    const float tz = p_i.z() - camera_W.z();
    const float horizontal2 = tx * tx + ty * ty;
    if (restricted) {
      // glm::normalize of a zero vector is NaN and MatterSim's `cos_angle >= cos_half_hfov`
      // then fails: a neighbour straight above or below is never in the field of view. Test
      // that case explicitly so no NaN is ever formed. Near-zero (0.2 mm) offsets stay far
      // above float underflow and normalise as glm does: v * (1 / sqrt(v.v)).
      if (!(horizontal2 > 0.0f)) continue;
      const float inv_len = 1.0f / std::sqrt(horizontal2);
      const float cos_angle = (tx * inv_len) * ux + (ty * inv_len) * uy;
      if (!(static_cast<double>(cos_angle) >= cos_half_hfov)) continue;
    }
    double rel_heading = 0, rel_elevation = 0, rel_distance = 0;
    relativeAngles(tx, ty, tz, ux, uy, state.elevation, rel_heading, rel_elevation, rel_distance);
    const double key = std::sqrt(rel_heading * rel_heading + rel_elevation * rel_elevation);

    // Insertion into the sorted list. The strict comparison keeps ties in connectivity-file
    // order and never moves an entry in front of the current location (slot 0). For lists of
    // at most 16 entries (real nodes have <= 14) libstdc++'s std::sort, which MatterSim uses, is
    // the same insertion sort, so the orders agree even on ties.
    nav.push_back(ViewPoint{&graph.viewpointId(i), i, p_i.x(), p_i.y(), p_i.z(), rel_heading,
                            rel_elevation, rel_distance});
    keys.push_back(key);
    if (candidate_of) candidate_of->push_back(static_cast<int>(k));
    std::size_t j = nav.size() - 1;
    if (keys[j - 1] > key) {
      const ViewPoint moving = nav[j];
      while (j > 1 && keys[j - 1] > key) {
        nav[j] = nav[j - 1];
        keys[j] = keys[j - 1];
        if (candidate_of) (*candidate_of)[j] = (*candidate_of)[j - 1];
        --j;
      }
      nav[j] = moving;
      keys[j] = key;
      if (candidate_of) (*candidate_of)[j] = static_cast<int>(k);
    }
  }
}

}  // namespace navbridge::bridge
