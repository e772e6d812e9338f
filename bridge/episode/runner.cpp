#include "bridge/episode/runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "agent/directions.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/runner_state.h"
#include "bridge/metrics/continuous.h"
#include "bridge/motion/localiser.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/rng.h"
#include "sim/pose.h"

namespace navbridge::bridge {

std::uint64_t episodeSeed(std::uint64_t run_seed, const std::string& instr_id) {
  return textSeed(run_seed, instr_id);
}

EpisodeRunner::EpisodeRunner(const EmbodiedWorld& world, BridgeConfig config)
    : world_(world), config_(std::move(config)) {
  NAVBRIDGE_CHECK(world_.graph != nullptr, "EmbodiedWorld without a graph");
  if (config_.mode != BridgeMode::kTeleport) {
    NAVBRIDGE_CHECK(world_.collision != nullptr, "kinematic and physics modes need a scene");
  }
  // Teleport mode plans too when it has a scene: for agents off the graph (their moves, the
  // oracles' geodesics and the body's metrics).
  if (world_.collision) {
    planner_ = std::make_unique<Planner>(*world_.collision, world_.body, config_.planner);
  }
  if (config_.mode == BridgeMode::kPhysics) {
    NAVBRIDGE_CHECK(world_.physics != nullptr, "physics mode needs a physics scene");
    physics_ = std::make_unique<sim::PhysicsWorld>(*world_.physics, world_.body,
                                                   config_.controller.physics);
  }
  NAVBRIDGE_CHECK(!(config_.rendering && config_.lookup), "rendered and lookup observations");
  if (config_.rendering) view_observer_ = config_.rendering->makeObserver(world_.name);
  if (config_.lookup) {
    std::vector<std::string> nodes;
    for (int i = 0; i < world_.graph->size(); ++i) {
      if (world_.graph->included(i)) nodes.push_back(world_.graph->viewpointId(i));
    }
    config_.lookup->requireNodes(world_.name, nodes);
  }
  localiser_ =
      std::make_unique<Localiser>(*world_.graph, world_.collision, config_.localise_radius_m);
}

CandidateOrigin parseCandidateOrigin(const std::string& name, const std::string& source) {
  if (name == "graph-camera") return CandidateOrigin::kGraphCamera;
  if (name == "body-camera") return CandidateOrigin::kBodyCamera;
  throw InputError(source, "candidates",
                   "expected graph-camera or body-camera, got '" + name + "'");
}

Eigen::Vector3d candidateOrigin(const NavGraph& g, int node, const Eigen::Vector3d& p_W_floor,
                                double camera_height_m, CandidateOrigin rule) {
  if (rule == CandidateOrigin::kBodyCamera) {
    return p_W_floor + Eigen::Vector3d(0, 0, camera_height_m);
  }
  return {p_W_floor.x(), p_W_floor.y(), g.position(node).z()};
}

void observeCandidates(const NavGraph& g, int node, const Eigen::Vector3d& p_W_camera,
                       double heading_rad, int step, agent::Observation& obs) {
  obs.step = step;
  obs.viewpoint_id = g.viewpointId(node);
  obs.heading_rad = heading_rad;
  obs.elevation_rad = 0.0;
  const IndexRange nb = g.neighbours(node);
  obs.candidates.resize(nb.size());
  for (std::size_t k = 0; k < nb.size(); ++k) {
    const int j = nb[k];
    const Eigen::Vector3d d = g.position(j) - p_W_camera;
    agent::Candidate& c = obs.candidates[k];
    c.viewpoint_id = g.viewpointId(j);
    c.rel_heading_rad = wrapPi(headingOf(d.x(), d.y()) - heading_rad);
    c.rel_elevation_rad =
        (d.head<2>().norm() == 0.0 && d.z() == 0.0) ? 0.0 : elevationOf(d.x(), d.y(), d.z());
    c.distance_m = d.norm();
    c.heading_rad = wrapTwoPi(heading_rad + c.rel_heading_rad);
    c.elevation_rad = c.rel_elevation_rad + obs.elevation_rad;
    c.direction_bin = agent::directionBin(c.heading_rad, c.elevation_rad);
    c.rel_direction_bin = agent::directionBin(c.rel_heading_rad, c.rel_elevation_rad);
  }
}

EpisodeRunner::~EpisodeRunner() = default;

int EpisodeRunner::maxActions() const {
  return space_ == agent::ActionSpace::kGraph ? config_.max_actions : config_.max_moves;
}

// The privileged geodesics of an episode (agent/geodesic_view.h), over the runner's planner: the
// direct plan to the goal; when the planner finds none within its budget (long paths across a
// house), the path by the graph: a leg to a nearby node, the edges' plans (cached, seeded by
// the edge as the runner's own moves) along the graph's shortest path to the goal node, and a
// leg from there to a goal that is not the node's floor point.
class EpisodeRunner::Geodesic : public agent::GeodesicView {
 public:
  Geodesic(const Planner& planner, const NavGraph& graph, PlanCache& cache, int goal_node,
           const Eigen::Vector3d& goal_W)
      : planner_(planner), graph_(graph), cache_(cache), goal_node_(goal_node), goal_W_(goal_W) {}
  Point goal() const override { return {goal_W_.x(), goal_W_.y(), goal_W_.z()}; }
  std::vector<Point> pathToGoal(const Point& from) const override {
    const Eigen::Vector3d p(from[0], from[1], from[2]);
    std::vector<Point> out;
    // Seeded by the pose (poseSeed), so the same pose gives the same path in every episode.
    PlanResult plan = planner_.plan(p, goal_W_, poseSeed(p, -2));
    if (!reaches(plan)) plan = byGraph(p);
    if (plan.status != PlanStatus::kPlanned) return out;
    for (const auto& q : plan.path_W) out.push_back({q.x(), q.y(), q.z()});
    return out;
  }

 private:
  // A plan between floors can end on the wrong one (the walking surface is the highest under
  // the higher floor): it must end at the goal's height.
  bool reaches(const PlanResult& plan) const {
    return plan.status == PlanStatus::kPlanned &&
           std::abs(plan.path_W.back().z() - goal_W_.z()) <= planner_.body().max_step_height_m;
  }

  PlanResult edge(int a, int b) const {
    if (auto cached = cache_.find(a, b)) return *cached;
    const std::uint64_t seed =
        (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b);
    PlanResult plan = planner_.plan(graph_.floorPoint(a), graph_.floorPoint(b), seed);
    cache_.store(a, b, plan);
    return plan;
  }

  PlanResult byGraph(const Eigen::Vector3d& p) const {
    // The nearest few nodes on the body's floor, by straight-line distance.
    std::vector<std::pair<double, int>> nodes;
    for (int i = 0; i < static_cast<int>(graph_.size()); ++i) {
      const Eigen::Vector3d d = graph_.floorPoint(i) - p;
      if (std::abs(d.z()) < 1.0) nodes.emplace_back(d.head<2>().norm(), i);
    }
    std::sort(nodes.begin(), nodes.end());
    PlanResult failed;
    for (std::size_t k = 0; k < std::min<std::size_t>(3, nodes.size()); ++k) {
      const int n = nodes[k].second;
      const std::vector<int> hops = graph_.shortestPath(n, goal_node_);
      if (hops.empty()) continue;
      PlanResult path = planner_.plan(p, graph_.floorPoint(n), poseSeed(p, n));
      if (path.status != PlanStatus::kPlanned) continue;
      bool ok = true;
      const auto append = [&](const PlanResult& leg) {
        path.path_W.insert(path.path_W.end(), leg.path_W.begin() + 1, leg.path_W.end());
        path.length_m += leg.length_m;
      };
      for (std::size_t h = 1; h < hops.size() && ok; ++h) {
        const PlanResult leg = edge(hops[h - 1], hops[h]);
        ok = leg.status == PlanStatus::kPlanned;
        if (ok) append(leg);
      }
      const Eigen::Vector3d end = graph_.floorPoint(goal_node_);
      if (ok && (goal_W_ - end).norm() > 1e-9) {
        const PlanResult leg = planner_.plan(end, goal_W_, poseSeed(end, -2));
        ok = reaches(leg);
        if (ok) append(leg);
      }
      if (!ok) continue;
      path.straight = false;
      return path;
    }
    return failed;
  }

  const Planner& planner_;
  const NavGraph& graph_;
  PlanCache& cache_;
  int goal_node_;
  Eigen::Vector3d goal_W_;
};

bool EpisodeRunner::onSurface() const {
  return planner_ &&
         (config_.mode != BridgeMode::kTeleport || space_ != agent::ActionSpace::kGraph);
}

Eigen::Vector3d EpisodeRunner::goalPoint() const {
  if (episode_.goal_position) {
    const auto& g = *episode_.goal_position;
    return {g[0], g[1], g[2]};
  }
  return world_.graph->floorPoint(reference_.back());
}

EpisodeRecord EpisodeRunner::run(const Episode& episode, agent::Agent& agent, std::uint64_t seed) {
  reset(episode, seed, agent.name(), agent.actionSpace());
  agent.reset(start_);
  while (!done_) step(agent.act(obs_));
  return std::move(out_);
}

const agent::Observation& EpisodeRunner::reset(const Episode& episode, std::uint64_t seed,
                                               const std::string& agent_name) {
  return reset(episode, seed, agent_name, agent::ActionSpace::kGraph);
}

const agent::Observation& EpisodeRunner::reset(const Episode& episode, std::uint64_t seed,
                                               const std::string& agent_name,
                                               agent::ActionSpace space) {
  const NavGraph& g = *world_.graph;
  if (space != agent::ActionSpace::kGraph && !planner_) {
    throw InputError(agent_name, "action space",
                     std::string(agent::actionSpaceName(space)) +
                         " actions need the world's scene (a robot and meshes; not teleport "
                         "mode without a scene)");
  }
  space_ = space;
  episode_ = episode;
  out_ = EpisodeRecord{};
  out_.instr_id = episode.instr_id;
  out_.scan = episode.scan;
  out_.mode = config_.mode;
  out_.agent = agent_name;
  out_.noisy = noisy();
  out_.reference_path = episode.path;
  out_.action_space = agent::actionSpaceName(space);
  reference_.clear();
  for (const auto& id : episode.path) {
    const auto ix = g.find(id);
    NAVBRIDGE_CHECK(ix.has_value(), "episode viewpoint not in graph (validate episodes first)");
    reference_.push_back(*ix);
  }

  state_ = std::make_unique<State>();
  State& s = *state_;
  s.node = reference_.front();
  s.heading_rad = wrapTwoPi(episode.heading_rad);
  s.p_W = g.floorPoint(s.node);
  if (onSurface()) {
    const double top = planner_->surfaceTop(s.p_W.z(), s.p_W.z());
    if (const auto p = planner_->surfacePoint(s.p_W.x(), s.p_W.y(), top)) s.p_W = *p;
  }
  s.rng = noiseGenerator(seed);
  const NoiseConfig& noise = config_.noise;
  if (noisy()) {
    if (noise.drift > 0.0) s.drift_sign = (s.rng() & 1u) ? 1.0 : -1.0;
    if (noise.start > 0.0 && (noise.start_radius_m > 0.0 || noise.start_yaw_sigma_rad > 0.0)) {
      // Uniform in the disc of the start radius; the body stops short of anything in the way.
      const double r = noise.start * noise.start_radius_m * std::sqrt(random::canonical(s.rng));
      const double a = 2.0 * 3.141592653589793 * random::canonical(s.rng);
      const Eigen::Vector3d to = s.p_W + Eigen::Vector3d(r * std::sin(a), r * std::cos(a), 0.0);
      const Eigen::Vector3d node_floor = s.p_W;
      walkClamped(s, to, planner_->surfaceTop(s.p_W.z(), s.p_W.z()), nullptr);
      s.heading_rad = wrapTwoPi(
          s.heading_rad + truncatedGaussian(s.rng, 0.0, noise.start * noise.start_yaw_sigma_rad,
                                            noise.truncate_sigma));
      s.on_node = s.p_W == node_floor;
    }
  }
  if (physics_) physics_->reset(sim::PlanarPose{s.p_W.x(), s.p_W.y(), s.p_W.z(), s.heading_rad});
  relocalise(s, nullptr);
  record(s, true);

  start_ = agent::EpisodeStart{episode.instr_id,     episode.scan,  episode.instruction,
                               episode.path.front(), s.heading_rad, seed};
  start_.forward_step_m = world_.body.forward_step_m;
  start_.turn_angle_rad = world_.body.turn_angle_rad;
  start_.waypoint_max_m = config_.waypoint_max_m;
  start_.success_distance_m = config_.success_distance_m;
  geodesic_ = planner_ ? std::make_unique<Geodesic>(*planner_, g, *world_.plan_cache,
                                                    reference_.back(), goalPoint())
                       : nullptr;
  s.action_poses.assign(1, {s.t_s, s.p_W, s.heading_rad});
  discrete_.assign(1, s.node);
  out_.actions.reserve(static_cast<std::size_t>(std::min(config_.max_actions, 64)));
  step_ = 0;
  done_ = false;
  obs_.last.reset();
  obs_.off_graph = false;
  if (maxActions() <= 0) {
    finish(EpisodeEnd::kMaxActions);
  } else {
    observe(0);
  }
  return obs_;
}

void EpisodeRunner::observe(int step) {
  const State& s = *state_;
  // The agent's candidates are relative to the pose the bridge believes (the true pose
  // without localisation noise), by the run's rule (candidateOrigin).
  const Eigen::Vector3d origin = candidateOrigin(*world_.graph, s.node, s.p_W_believed,
                                                 world_.body.camera_height_m, config_.candidates);
  observeCandidates(*world_.graph, s.node, origin, s.heading_believed_rad, step, obs_);
  obs_.x_m = s.p_W_believed.x();
  obs_.y_m = s.p_W_believed.y();
  obs_.z_m = s.p_W_believed.z();
  obs_.geodesic = geodesic_.get();
  // Views are rendered where the camera really is; their angles are relative to the
  // believed heading, like the candidates'.
  if (view_observer_) {
    view_observer_->observe(s.p_W + Eigen::Vector3d(0, 0, world_.body.camera_height_m), obs_);
    obs_.features_source = "rendered";
    if (config_.image_channels != 0) {
      // What `navbridge render` gives at this camera: the true pose and heading.
      if (!image_view_) image_view_ = std::make_unique<sim::ViewImage>();
      const sim::ViewImage& view = *image_view_;
      view_observer_->renderer().renderView(
          sim::bodyCamera(s.p_W, s.heading_rad, obs_.elevation_rad, world_.body),
          config_.image_channels, *image_view_);
      agent::EgocentricImage& im = obs_.image;
      im.width = view.width;
      im.height = view.height;
      im.rgb.clear();
      im.depth_m.clear();
      if (config_.image_channels & sim::kRgb) im.rgb = view.rgb;
      if (config_.image_channels & sim::kDepth) im.depth_m = view.depth_m;
    }
  } else if (config_.lookup) {
    // The localised node's features, whatever the body really sees (docs/eval.md).
    config_.lookup->observe(world_.name, obs_);
    obs_.features_source = "lookup";
  }
}

PoseSample EpisodeRunner::pose() const {
  if (!state_) return PoseSample{};
  return {state_->t_s, state_->p_W, state_->heading_rad};
}

StepResult EpisodeRunner::step(const agent::Action& action) {
  StepResult result;
  if (done_) {
    result.done = true;
    result.pose = pose();
    return result;
  }
  const NavGraph& g = *world_.graph;
  State& s = *state_;
  if (action.stop) {
    out_.stop_reason = action.reason;
    finish(EpisodeEnd::kStop);
  } else if (space_ == agent::ActionSpace::kGraph &&
             (action.candidate < 0 ||
              action.candidate >= static_cast<int>(obs_.candidates.size()))) {
    out_.error =
        fmt::format("agent chose candidate {} of {}", action.candidate, obs_.candidates.size());
    finish(EpisodeEnd::kError);
  } else {
    const bool graph = space_ == agent::ActionSpace::kGraph;
    const int target =
        graph ? g.neighbours(s.node)[static_cast<std::size_t>(action.candidate)] : -1;
    ActionRecord rec;
    rec.step = step_;
    if (graph) rec.target = g.viewpointId(target);
    const double t0 = s.t_s;
    const int contacts0 = s.contacts;
    if (!graph) {
      const std::string invalid = executeSpaceAction(s, action, rec);
      if (!invalid.empty()) {
        out_.error = invalid;
        finish(EpisodeEnd::kError);
        result.done = done_;
        result.pose = pose();
        return result;
      }
    } else {
      switch (config_.mode) {
        case BridgeMode::kTeleport:
          executeTeleport(s, target, rec);
          break;
        case BridgeMode::kKinematic:
          executeKinematic(s, target, rec);
          break;
        case BridgeMode::kPhysics:
          executePhysics(s, target, rec);
          break;
      }
    }
    rec.sim_time_s = s.t_s - t0;
    rec.contacts = s.contacts - contacts0;
    if (graph && config_.mode == BridgeMode::kTeleport) {
      s.node = target;
      relocalise(s, nullptr);
    } else {
      relocalise(s, &rec);
      const Eigen::Vector3d cam =
          s.p_W_believed + Eigen::Vector3d(0, 0, world_.body.camera_height_m);
      const Localisation loc = localiser_->localise(s.p_W_believed, cam);
      s.node = loc.node;
      rec.off_graph = loc.off_graph;
      rec.localise_distance_m = loc.distance_m;
    }
    rec.localised = g.viewpointId(s.node);
    discrete_.push_back(s.node);
    s.action_poses.push_back({s.t_s, s.p_W, s.heading_rad});
    if (out_.first_failure.empty() && rec.outcome != ActionOutcome::kReached)
      out_.first_failure = actionOutcomeName(rec.outcome);
    if (out_.first_failure.empty() && rec.off_graph) out_.first_failure = "off-graph";
    out_.actions.push_back(std::move(rec));
    result.action = &out_.actions.back();
    ++step_;
    const ActionRecord& done = out_.actions.back();
    agent::ActionFeedback last;
    last.target = done.target;
    last.outcome = actionOutcomeName(done.outcome);
    last.reason = done.reason;
    last.off_graph = done.off_graph;
    last.contacts = done.contacts;
    last.x_m = s.p_W.x();
    last.y_m = s.p_W.y();
    last.z_m = s.p_W.z();
    last.heading_rad = s.heading_rad;
    if (config_.mode != BridgeMode::kTeleport && config_.noise.localisation_agent_sees_belief) {
      last.believed = agent::FloorPose{s.p_W_believed.x(), s.p_W_believed.y(), s.p_W_believed.z(),
                                       s.heading_believed_rad};
    }
    obs_.last = std::move(last);
    obs_.off_graph = done.off_graph;
    if (s.fell) {
      finish(EpisodeEnd::kFell);
    } else if (step_ >= maxActions()) {
      finish(EpisodeEnd::kMaxActions);
    } else {
      observe(step_);
      result.observation = &obs_;
    }
  }
  result.done = done_;
  result.pose = pose();
  return result;
}

EpisodeRecord EpisodeRunner::abort(const Episode& episode, std::uint64_t seed,
                                   const std::string& agent_name, const std::string& message) {
  if (done_ || !state_ || out_.instr_id != episode.instr_id) reset(episode, seed, agent_name);
  out_.error = message;
  if (done_) {
    // reset() ended it already (max_actions 0): only the end and the scores change.
    out_.end = EpisodeEnd::kError;
    if (out_.first_failure.empty()) out_.first_failure = "error";
    scoreAsFailure(out_);
  } else {
    finish(EpisodeEnd::kError);
  }
  return std::move(out_);
}

EpisodeRecord errorRecordAtStart(const NavGraph& g, const Episode& episode, BridgeMode mode,
                                 const std::string& agent_name, const std::string& message) {
  EpisodeRecord r;
  r.instr_id = episode.instr_id;
  r.scan = episode.scan;
  r.mode = mode;
  r.agent = agent_name;
  r.reference_path = episode.path;
  r.end = EpisodeEnd::kError;
  r.error = message;
  r.first_failure = "error";
  std::vector<int> reference;
  for (const auto& id : episode.path) {
    if (const auto ix = g.find(id)) reference.push_back(*ix);
  }
  if (reference.size() != episode.path.size() || reference.empty()) {
    // Not on this graph: nothing can be measured (null, left out of the distance means).
    const double inf = std::numeric_limits<double>::infinity();
    r.discrete.navigation_error = r.discrete.oracle_error = inf;
    r.continuous.navigation_error = inf;
    return r;
  }
  r.discrete_path = {episode.path.front()};
  r.discrete = scoreEpisode(g, reference, {reference.front()});
  // Without the body, the graph distance from the start node (teleport mode's continuous NE).
  r.continuous.navigation_error = r.discrete.navigation_error;
  scoreAsFailure(r);
  return r;
}

void EpisodeRunner::finish(EpisodeEnd end) {
  const NavGraph& g = *world_.graph;
  State& s = *state_;
  out_.end = end;
  record(s, true);
  out_.trajectory = std::move(s.trajectory);
  out_.contacts = s.contacts;
  out_.contact_points = std::move(s.contact_points);
  out_.sim_time_s = s.t_s;
  out_.fell = s.fell_outcome;
  const StuckConfig& st = config_.stuck;
  const int window = std::max(1, st.window_actions);
  for (std::size_t k = static_cast<std::size_t>(window); k < s.action_poses.size(); ++k) {
    const PoseSample& a = s.action_poses[k - static_cast<std::size_t>(window)];
    const PoseSample& b = s.action_poses[k];
    if ((b.p_W - a.p_W).norm() < st.distance_m &&
        std::abs(wrapPi(b.heading_rad - a.heading_rad)) < st.angle_rad) {
      out_.stuck = true;
      out_.stuck_action = static_cast<int>(k) - 1;
      break;
    }
  }
  out_.discrete_path.clear();  // abort() may finish an episode whose finish() threw
  for (int i : discrete_) out_.discrete_path.push_back(g.viewpointId(i));
  MetricOptions mo;
  mo.success_distance_m = config_.success_distance_m;
  out_.discrete = scoreEpisode(g, reference_, discrete_, mo);
  computeContinuous(episode_, s, out_);
  if (end == EpisodeEnd::kError) {
    // A failed episode is a failure whatever its last pose (docs/metrics.md).
    if (out_.first_failure.empty()) out_.first_failure = "error";
    scoreAsFailure(out_);
  }
  done_ = true;
}

void EpisodeRunner::computeContinuous(const Episode& episode, State& s, EpisodeRecord& out) {
  const NavGraph& g = *world_.graph;
  const int start = *g.find(episode.path.front());
  const int goal = *g.find(episode.path.back());
  ContinuousMetrics& c = out.continuous;
  std::vector<Eigen::Vector3d> traj;
  for (const auto& p : out.trajectory) {
    if (traj.empty() || (traj.back() - p.p_W).norm() > 0.0) traj.push_back(p.p_W);
  }
  c.trajectory_length = polyLength(traj);
  c.collisions = out.contacts;
  const Eigen::Vector3d goal_floor = goalPoint();
  if (onSurface()) {
    const PlanResult to_goal = planner_->plan(s.p_W, goal_floor, poseSeed(s.p_W, goal));
    if (to_goal.status == PlanStatus::kPlanned) {
      c.navigation_error = to_goal.length_m;
    } else {
      c.navigation_error = (goal_floor - s.p_W).norm();
      c.navigation_error_euclidean = true;
    }
  } else {
    // Teleport without a scene: the body stands on a node; the graph distance is the geodesic.
    c.navigation_error = g.distance(s.node, goal);
  }
  // Without a path for the body the geodesic distance is infinite: no success, whatever the
  // straight-line distance (a body stuck on the storey above its goal is not "within 3 m").
  c.success =
      !c.navigation_error_euclidean && c.navigation_error < config_.success_distance_m ? 1.0 : 0.0;
  const double l_star = g.distance(start, goal);
  const double denom = std::max(c.trajectory_length, l_star);
  // As the discrete SPL (docs/metrics.md): the ratio is 1 when its denominator is L*, also for
  // L* = 0 or an L* that is infinite (a goal off the start's component: success * NaN before).
  c.spl = c.success * (denom == l_star ? 1.0 : l_star / denom);
  std::vector<Eigen::Vector3d> ref;
  for (const auto& id : episode.path) ref.push_back(g.floorPoint(*g.find(id)));
  // As VLN-CE, both sequences are dense: the true trajectory and the reference polyline through
  // the nodes' floor points, each resampled every ndtw_resample_m.
  c.ndtw = euclideanNdtw(
      resample(traj.empty() ? std::vector<Eigen::Vector3d>{s.p_W} : traj, config_.ndtw_resample_m),
      resample(ref, config_.ndtw_resample_m), config_.success_distance_m);
  // As VLN-CE's oracle success: some pose of the true trajectory within the success distance
  // of the goal (straight line); SDTW as in Ilharco et al., success times nDTW.
  double closest = (s.p_W - goal_floor).norm();
  for (const auto& p : traj) closest = std::min(closest, (p - goal_floor).norm());
  c.oracle_success = closest < config_.success_distance_m ? 1.0 : 0.0;
  c.sdtw = c.success * c.ndtw;
}

}  // namespace navbridge::bridge
