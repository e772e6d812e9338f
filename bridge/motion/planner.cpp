#include "bridge/motion/planner.h"

#include <fmt/format.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/terminationconditions/IterationTerminationCondition.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "sim/core/error.h"
#include "sim/core/rng.h"
#include "sim/core/yaml_config.h"
#include "sim/pose.h"

namespace navbridge::bridge {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// Seeds OMPL's global generator once, before any OMPL object exists, and silences its console
// output (outcomes are reported as values).
void initOmplOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    ompl::RNG::setSeed(1);
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  });
}

// Uniform and near samples of (x, y) in a box from the query's own generator.
class SeededSampler : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, Eigen::Vector2d lo, Eigen::Vector2d hi,
                std::uint64_t seed)
      : ob::StateSampler(space), lo_(lo), hi_(hi), rng_(seed) {}

  void sampleUniform(ob::State* state) override {
    set(state, lo_.x() + random::fraction53(rng_) * (hi_.x() - lo_.x()),
        lo_.y() + random::fraction53(rng_) * (hi_.y() - lo_.y()));
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const auto* n = near->as<ob::RealVectorStateSpace::StateType>();
    set(state, n->values[0] + (2.0 * random::fraction53(rng_) - 1.0) * distance,
        n->values[1] + (2.0 * random::fraction53(rng_) - 1.0) * distance);
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) override {
    const auto* m = mean->as<ob::RealVectorStateSpace::StateType>();
    // Box-Muller from our own uniform draws (std::normal_distribution is not portable).
    const double u1 = std::max(random::fraction53(rng_), 1e-300);
    const double u2 = random::fraction53(rng_);
    const double r = std::sqrt(-2.0 * std::log(u1)) * std_dev;
    set(state, m->values[0] + r * std::cos(kTwoPi * u2), m->values[1] + r * std::sin(kTwoPi * u2));
  }

 private:
  void set(ob::State* state, double x, double y) const {
    auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    s->values[0] = std::clamp(x, lo_.x(), hi_.x());
    s->values[1] = std::clamp(y, lo_.y(), hi_.y());
  }
  Eigen::Vector2d lo_;
  Eigen::Vector2d hi_;
  std::mt19937_64 rng_;
};

// Planners whose internal generators are re-seeded per query.
class SeededRRTConnect : public og::RRTConnect {
 public:
  SeededRRTConnect(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::RRTConnect(si) {
    rng_.setLocalSeed(seed);
  }
};
class SeededPRMstar : public og::PRMstar {
 public:
  SeededPRMstar(const ob::SpaceInformationPtr& si, std::uint32_t seed) : og::PRMstar(si) {
    rng_.setLocalSeed(seed);
  }
};

Eigen::Vector2d xy(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return {v->values[0], v->values[1]};
}

// The walking-surface motion checks OMPL calls, in terms of the Planner's surface walk.
class SurfaceMotionValidator : public ob::MotionValidator {
 public:
  SurfaceMotionValidator(const ob::SpaceInformationPtr& si, const Planner& planner, double top)
      : ob::MotionValidator(si), planner_(planner), top_(top) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const auto a = planner_.surfacePoint(xy(s1).x(), xy(s1).y(), top_);
    const auto b = planner_.surfacePoint(xy(s2).x(), xy(s2).y(), top_);
    if (!a || !b) {
      ++invalid_;
      return false;
    }
    const bool ok = planner_.walkStraight(*a, *b, top_).ok;
    ok ? ++valid_ : ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    if (checkMotion(s1, s2)) return true;
    // Bisect for the last valid fraction along the motion (the start is valid).
    double lo = 0.0;
    double hi = 1.0;
    ob::State* probe = si_->allocState();
    for (int it = 0; it < 8; ++it) {
      const double mid = 0.5 * (lo + hi);
      si_->getStateSpace()->interpolate(s1, s2, mid, probe);
      (checkMotion(s1, probe) ? lo : hi) = mid;
    }
    if (last_valid.first != nullptr)
      si_->getStateSpace()->interpolate(s1, s2, lo, last_valid.first);
    last_valid.second = lo;
    si_->freeState(probe);
    return false;
  }

 private:
  const Planner& planner_;
  double top_;
};

double polylineLength(const std::vector<Eigen::Vector3d>& p) {
  double len = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

}  // namespace

const char* planStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kPlanned:
      return "planned";
    case PlanStatus::kNoPlan:
      return "no-plan";
    case PlanStatus::kStartInCollision:
      return "start-in-collision";
    case PlanStatus::kGoalInCollision:
      return "goal-in-collision";
  }
  return "unknown";
}

namespace {
constexpr PlannerAlgorithm kPlannerAlgorithms[] = {
    PlannerAlgorithm::kRrtConnect, PlannerAlgorithm::kPrmStar, PlannerAlgorithm::kBitStar};
}  // namespace

const char* plannerAlgorithmName(PlannerAlgorithm algorithm) {
  switch (algorithm) {
    case PlannerAlgorithm::kPrmStar:
      return "prmstar";
    case PlannerAlgorithm::kBitStar:
      return "bitstar";
    case PlannerAlgorithm::kRrtConnect:
      break;
  }
  return "rrtconnect";
}

PlannerConfig loadPlannerConfig(const std::string& path) {
  const YAML::Node root = yaml::loadMapping(path, "planner settings");
  PlannerConfig c;
  for (const yaml::Entry& entry : yaml::entries(root, path)) {
    const std::string& key = entry.key;
    const YAML::Node& v = entry.value;
    auto number = [&](double lo, double hi) { return yaml::number(v, path, key, lo, hi); };
    if (key == "algorithm") {
      const std::string name = yaml::string(v, path, key);
      bool known = false;
      for (PlannerAlgorithm a : kPlannerAlgorithms) {
        if (name == plannerAlgorithmName(a)) {
          c.algorithm = a;
          known = true;
        }
      }
      if (!known) {
        throw InputError(path, key, "expected rrtconnect, prmstar or bitstar, got " + name);
      }
    } else if (key == "max_iterations") {
      c.max_iterations = static_cast<int>(yaml::integer(v, path, key, 1, 1000000000));
    } else if (key == "max_time_s") {
      c.max_time_s = number(0.0, 86400.0);
    } else if (key == "resolution_m") {
      c.resolution_m = number(0.005, 1.0);
    } else if (key == "bounds_margin_m") {
      c.bounds_margin_m = number(0.0, 100.0);
    } else if (key == "goal_snap_m") {
      c.goal_snap_m = number(0.0, 10.0);
    } else if (key == "start_snap_m") {
      c.start_snap_m = number(0.0, 10.0);
    } else {
      throw InputError(path, key,
                       "unknown key (accepted: algorithm, max_iterations, max_time_s, "
                       "resolution_m, bounds_margin_m, goal_snap_m, start_snap_m)");
    }
  }
  return c;
}

Planner::Planner(const sim::CollisionWorld& world, const sim::BodySpec& body, PlannerConfig config)
    : world_(world), body_(body), config_(std::move(config)) {
  initOmplOnce();
}

Planner::~Planner() = default;

double Planner::surfaceTop(double z_a, double z_b) const {
  return std::max(z_a, z_b) + body_.max_step_height_m + 0.05;
}

std::optional<Eigen::Vector3d> Planner::surfacePoint(double x, double y, double top) const {
  const sim::SupportResult s = world_.supportBelow(body_, x, y, top, 4.0);
  if (!s.found) return std::nullopt;
  return Eigen::Vector3d(x, y, s.z_m);
}

SurfaceWalk Planner::walkStraight(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                  double top) const {
  SurfaceWalk walk;
  const Eigen::Vector2d d = (to - from).head<2>();
  const double len = d.norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / config_.resolution_m)));
  auto at = [&](const Eigen::Vector3d& p) {
    sim::PlanarPose pose;
    pose.x_m = p.x();
    pose.y_m = p.y();
    pose.z_m = p.z();
    return sim::toIsometry(pose);
  };
  auto fail = [&](const char* cause, int object) {
    walk.ok = false;
    walk.cause = cause;
    walk.object_id = object;
    return walk;
  };
  // First the surface alone (no floor, a rise above the step height), then collisions: a
  // segment across a too-high step is a `step` wherever on it the walk starts, even where the
  // body would touch something before reaching the step (one cause per physical reason, the
  // same in eval and validate).
  const auto start = surfacePoint(from.x(), from.y(), top);
  if (!start) return fail("no-floor", -1);
  walk.points_W.push_back(*start);
  for (int i = 1; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    const auto p = surfacePoint(from.x() + t * d.x(), from.y() + t * d.y(), top);
    if (!p) return fail("no-floor", -1);
    if (std::abs(p->z() - walk.points_W.back().z()) > body_.max_step_height_m) {
      return fail("step", -1);
    }
    walk.points_W.push_back(*p);
  }
  const sim::CollisionCheck c0 = world_.check(body_, at(walk.points_W.front()));
  if (c0.colliding) return fail("collision", c0.object_id);
  std::size_t run_start = 0;  // first sample of the current level run
  for (std::size_t i = 1; i < walk.points_W.size(); ++i) {
    const Eigen::Vector3d& prev = walk.points_W[i - 1];
    const Eigen::Vector3d& p = walk.points_W[i];
    if (std::abs(p.z() - prev.z()) < 1e-6) continue;
    // Close the level run with one continuous sweep, then check the new level's first pose.
    if (i - 1 > run_start) {
      const auto sw = world_.sweep(body_, at(walk.points_W[run_start]), at(prev));
      if (sw.hit) return fail("collision", sw.object_id);
    }
    const sim::CollisionCheck c = world_.check(body_, at(p));
    if (c.colliding) return fail("collision", c.object_id);
    run_start = i;
  }
  if (walk.points_W.size() - 1 > run_start) {
    const auto sw = world_.sweep(body_, at(walk.points_W[run_start]), at(walk.points_W.back()));
    if (sw.hit) return fail("collision", sw.object_id);
  }
  return walk;
}

PlanResult Planner::plan(const Eigen::Vector3d& p_W_start, const Eigen::Vector3d& p_W_goal,
                         std::uint64_t seed) const {
  PlanResult result;
  const double top = surfaceTop(p_W_start.z(), p_W_goal.z());
  auto free_at = [&](const Eigen::Vector3d& p) {
    sim::PlanarPose pose;
    pose.x_m = p.x();
    pose.y_m = p.y();
    pose.z_m = p.z();
    return world_.isFree(body_, sim::toIsometry(pose));
  };
  // The nearest free surface point within `radius` of p (rings of 16 directions), or nullopt.
  auto snap = [&](const Eigen::Vector3d& p, double radius, double ring_step) {
    // The floor of p itself, not a floor above it (a goal under an upper storey's floor is on
    // its own storey; the global top would find the upper one).
    const double p_top = std::min(top, surfaceTop(p.z(), p.z()));
    std::optional<Eigen::Vector3d> out = surfacePoint(p.x(), p.y(), p_top);
    if (out && free_at(*out)) return out;
    out.reset();
    for (double r = ring_step; r <= radius + 1e-9 && !out; r += ring_step) {
      for (int k = 0; k < 16 && !out; ++k) {
        const double a = kTwoPi * k / 16.0;
        const auto q = surfacePoint(p.x() + r * std::cos(a), p.y() + r * std::sin(a), p_top);
        if (q && free_at(*q) && std::abs(q->z() - p.z()) < 0.5) out = q;
      }
    }
    return out;
  };
  const auto start_surface = surfacePoint(p_W_start.x(), p_W_start.y(), top);
  if (!start_surface) {
    result.status = PlanStatus::kStartInCollision;
    result.reason = "no walkable floor under the start";
    return result;
  }
  // A body resting against furniture starts from the nearest free point next to it.
  const auto start = snap(*start_surface, config_.start_snap_m, 0.03);
  if (!start) {
    result.status = PlanStatus::kStartInCollision;
    result.reason =
        fmt::format("the body collides at the start and within {} m of it", config_.start_snap_m);
    return result;
  }
  // The goal: its surface point, or the nearest free one within goal_snap_m (Matterport3D
  // nodes can stand closer to furniture than a wide body allows).
  const auto goal = snap(p_W_goal, config_.goal_snap_m, 0.05);
  if (!goal) {
    result.status = PlanStatus::kGoalInCollision;
    result.reason = fmt::format("no free floor within {} m of the goal", config_.goal_snap_m);
    return result;
  }
  const bool start_moved = (*start - *start_surface).head<2>().norm() > 0.0;
  // The walking surface of this query (the highest floor below `top`) must be the goal's own
  // floor there: a goal under another storey's floor cannot be walked to on it.
  if (const auto g = surfacePoint(goal->x(), goal->y(), top);
      !g || std::abs(g->z() - goal->z()) > body_.max_step_height_m) {
    result.status = PlanStatus::kNoPlan;
    result.reason = fmt::format(
        "the goal's floor (z {:.2f} m) lies under another floor (z {:.2f} m) of the walking "
        "surface",
        goal->z(), g ? g->z() : std::numeric_limits<double>::quiet_NaN());
    return result;
  }

  const SurfaceWalk straight = walkStraight(*start, *goal, top);
  if (straight.ok) {
    result.status = PlanStatus::kPlanned;
    result.straight = true;
    result.path_W = {*start, *goal};
    result.length_m = polylineLength(straight.points_W);
    if (start_moved) {
      result.path_W.insert(result.path_W.begin(), *start_surface);
      result.length_m += (*start - *start_surface).norm();
    }
    return result;
  }
  result.blocking_object = straight.object_id;
  result.blocking_cause = straight.cause;

  // OMPL in (x, y) over a box around start and goal.
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  const Eigen::Vector2d lo =
      start->head<2>().cwiseMin(goal->head<2>()).array() - config_.bounds_margin_m;
  const Eigen::Vector2d hi =
      start->head<2>().cwiseMax(goal->head<2>()).array() + config_.bounds_margin_m;
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, lo.x());
  bounds.setLow(1, lo.y());
  bounds.setHigh(0, hi.x());
  bounds.setHigh(1, hi.y());
  space->setBounds(bounds);
  std::uint64_t sampler_seed = seed * 0x9E3779B97F4A7C15ull + 1;
  space->setStateSamplerAllocator([lo, hi, &sampler_seed](const ob::StateSpace* s) {
    return std::make_shared<SeededSampler>(s, lo, hi, sampler_seed++);
  });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([this, top, &free_at](const ob::State* s) {
    const auto p = surfacePoint(xy(s).x(), xy(s).y(), top);
    return p.has_value() && free_at(*p);
  });
  si->setMotionValidator(std::make_shared<SurfaceMotionValidator>(si, *this, top));
  si->setup();

  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> s0(space), s1(space);
  s0[0] = start->x();
  s0[1] = start->y();
  s1[0] = goal->x();
  s1[1] = goal->y();
  pdef->setStartAndGoalStates(s0, s1, 0.05);

  const auto planner_seed = static_cast<std::uint32_t>((seed ^ (seed >> 32)) & 0xffffffffu);
  ob::PlannerPtr planner;
  if (config_.algorithm == PlannerAlgorithm::kPrmStar) {
    planner = std::make_shared<SeededPRMstar>(si, planner_seed);
  } else if (config_.algorithm == PlannerAlgorithm::kBitStar) {
    planner = std::make_shared<og::BITstar>(si);
  } else {
    auto rrt = std::make_shared<SeededRRTConnect>(si, planner_seed);
    rrt->setRange(2.0);
    planner = rrt;
  }
  planner->setProblemDefinition(pdef);
  planner->setup();
  ob::IterationTerminationCondition iterations(static_cast<unsigned>(config_.max_iterations));
  const ob::PlannerTerminationCondition ptc = ob::plannerOrTerminationCondition(
      iterations, ob::timedPlannerTerminationCondition(config_.max_time_s));
  const ob::PlannerStatus status = planner->solve(ptc);
  if (status != ob::PlannerStatus::EXACT_SOLUTION &&
      iterations.getTimesCalled() < static_cast<unsigned>(config_.max_iterations)) {
    // The wall-clock guard, not the iteration budget, ended the query: a no-plan here would
    // depend on the machine's load. It stops the episode (or the validation) instead.
    throw std::runtime_error(fmt::format(
        "planner: the wall-clock guard of {} s (max_time_s) ended a query after {} of {} "
        "iterations; the machine is too loaded or max_time_s too small for max_iterations",
        config_.max_time_s, iterations.getTimesCalled(), config_.max_iterations));
  }
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    result.status = PlanStatus::kNoPlan;
    result.reason = fmt::format(
        "{} found no path in {} iterations (straight segment: {}{})",
        plannerAlgorithmName(config_.algorithm), iterations.getTimesCalled(), straight.cause,
        straight.object_id >= 0 ? fmt::format(", object {}", straight.object_id) : std::string());
    return result;
  }
  auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  std::vector<Eigen::Vector3d> raw;
  for (const ob::State* s : path->getStates()) {
    const auto p = surfacePoint(xy(s).x(), xy(s).y(), top);
    raw.push_back(p ? *p : Eigen::Vector3d(xy(s).x(), xy(s).y(), start->z()));
  }
  raw.front() = *start;
  raw.back() = *goal;
  // Deterministic shortcutting: from each kept vertex jump to the farthest one reachable in a
  // straight surface walk.
  std::vector<Eigen::Vector3d> out{raw.front()};
  std::size_t i = 0;
  while (i + 1 < raw.size()) {
    std::size_t j = raw.size() - 1;
    while (j > i + 1 && !walkStraight(raw[i], raw[j], top).ok) --j;
    out.push_back(raw[j]);
    i = j;
  }
  // Smoothing: cut each corner (Chaikin: points at 1/4 and 3/4 of the adjacent segments) where
  // the cut stays a valid motion, twice.
  for (int pass = 0; pass < 2 && out.size() > 2; ++pass) {
    std::vector<Eigen::Vector3d> smooth{out.front()};
    for (std::size_t k = 1; k + 1 < out.size(); ++k) {
      const Eigen::Vector3d a = 0.75 * out[k] + 0.25 * out[k - 1];
      const Eigen::Vector3d b = 0.75 * out[k] + 0.25 * out[k + 1];
      const auto pa = surfacePoint(a.x(), a.y(), top);
      const auto pb = surfacePoint(b.x(), b.y(), top);
      if (pa && pb && walkStraight(smooth.back(), *pa, top).ok && walkStraight(*pa, *pb, top).ok &&
          walkStraight(*pb, out[k + 1], top).ok) {
        smooth.push_back(*pa);
        smooth.push_back(*pb);
      } else {
        smooth.push_back(out[k]);
      }
    }
    smooth.push_back(out.back());
    out = std::move(smooth);
  }
  if (start_moved) out.insert(out.begin(), *start_surface);
  result.status = PlanStatus::kPlanned;
  result.path_W = std::move(out);
  result.length_m = polylineLength(result.path_W);
  return result;
}

std::optional<PlanResult> PlanCache::find(int from, int to) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = plans_.find((static_cast<std::uint64_t>(static_cast<std::uint32_t>(from)) << 32) |
                        static_cast<std::uint32_t>(to));
  if (it == plans_.end()) return std::nullopt;
  return it->second;
}

void PlanCache::store(int from, int to, const PlanResult& plan) {
  std::lock_guard<std::mutex> lock(mutex_);
  plans_[(static_cast<std::uint64_t>(static_cast<std::uint32_t>(from)) << 32) |
         static_cast<std::uint32_t>(to)] = plan;
}

std::size_t PlanCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return plans_.size();
}

}  // namespace navbridge::bridge
