// The `navbridge` Python module: worlds and robots, the bridge step by step (EmbodiedSession),
// evaluation runs and their results, scoring, and the DAgger expert. docs/python.md.

#include <fmt/format.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "agent/dagger_expert.h"
#include "agent/directions.h"
#include "agent/external_agent.h"
#include "agent/marval_loader.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/session.h"
#include "bridge/graph/episodes.h"
#include "bridge/metrics/metrics.h"
#include "bridge/run/eval_setup.h"
#include "bridge/run/evaluation.h"
#include "bridge/run/nav_graph_view.h"
#include "bridge/world/world.h"
#include "python/common.h"
#include "python/world_dirs.h"
#include "python/worlds.h"
#include "sim/core/angles.h"
#include "sim/core/base64.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::python {
namespace {

namespace py = pybind11;
using bridge::BridgeMode;

py::object pyJson(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

/// Loaded worlds (graphs, and scenes when the mode needs them) with the robot they were loaded
/// for.
struct Worlds {
  std::shared_ptr<const bridge::EvalWorlds> worlds;
  std::string path;
  std::string scenes;
  std::string robot;
  BridgeMode mode = BridgeMode::kTeleport;

  const bridge::NavGraph& graph(const std::string& scan) const {
    return worlds->graphs().scan(scan);
  }
};

Worlds loadWorlds(const std::string& path, const std::string& mode, const std::string& robot,
                  const std::string& scenes) {
  Worlds w;
  w.mode = bridge::parseBridgeMode(mode, "mode");
  if (w.mode != BridgeMode::kTeleport && robot.empty())
    throw InputError("robot", "", "required in " + mode + " mode");
  w.path = path;
  w.scenes = scenes;
  w.robot = robot;
  w.worlds = sharedWorlds(path, scenes, robot, w.mode != BridgeMode::kTeleport,
                          w.mode == BridgeMode::kPhysics);
  return w;
}

/// A NavGraph with the worlds that own it kept alive.
struct Graph {
  std::shared_ptr<const bridge::EvalWorlds> owner;
  const bridge::NavGraph* g = nullptr;
  int index(const std::string& id) const {
    const auto ix = g->find(id);
    if (!ix) throw InputError(g->scanId(), "", "Could not find viewpointId: " + id);
    return *ix;
  }
};

// Floats as the bytes of little-endian float32 (numpy.frombuffer(b, "<f4") reads them).
py::bytes float32Bytes(const float* values, std::size_t count) {
  const std::vector<float> v(values, values + count);
  const std::vector<std::uint8_t> bytes = float32LittleEndian(v);
  return py::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

// The observation as a dict, with the fields of the cmd: protocol's step message for an agent
// of `space`: candidates for graph agents, the believed floor point ("position") for the others.
py::dict observationDict(const agent::Observation& o,
                         agent::ActionSpace space = agent::ActionSpace::kGraph) {
  py::dict d;
  d["step"] = o.step;
  d["viewpoint"] = o.viewpoint_id;
  d["heading"] = o.heading_rad;
  d["elevation"] = o.elevation_rad;
  d["off_graph"] = o.off_graph;
  const bool features = o.views.size() == 36;
  if (space == agent::ActionSpace::kGraph) {
    py::list cands;
    for (const auto& c : o.candidates) {
      py::dict cd;
      cd["viewpoint"] = c.viewpoint_id;
      cd["heading"] = c.rel_heading_rad;
      cd["elevation"] = c.rel_elevation_rad;
      cd["distance"] = c.distance_m;
      if (features) cd["feature"] = float32Bytes(c.feature.data(), c.feature.size());
      cands.append(cd);
    }
    d["candidates"] = cands;
  } else {
    d["position"] = py::make_tuple(o.x_m, o.y_m, o.z_m);
  }
  // The egocentric view when asked for (images=), as the cmd: protocol's "images" with bytes for
  // its base64: numpy.frombuffer(a["data"], a["dtype"]).reshape(a["shape"]).
  if (o.image.width > 0) {
    const auto h = static_cast<std::size_t>(o.image.height);
    const auto w = static_cast<std::size_t>(o.image.width);
    py::dict images;
    if (!o.image.rgb.empty()) {
      py::dict a;
      a["dtype"] = "uint8";
      a["shape"] = py::make_tuple(h, w, 3);
      a["data"] = py::bytes(reinterpret_cast<const char*>(o.image.rgb.data()), o.image.rgb.size());
      images["rgb"] = a;
    }
    if (!o.image.depth_m.empty()) {
      py::dict a;
      a["dtype"] = "<f4";
      a["shape"] = py::make_tuple(h, w);
      a["data"] = float32Bytes(o.image.depth_m.data(), o.image.depth_m.size());
      images["depth"] = a;
    }
    d["images"] = images;
  }
  // The 36 views' features, row v = view index v, as the cmd: protocol's "features" (version 3)
  // with bytes for its base64; None without observations.
  if (features) {
    const std::size_t size = o.views.front().feature.size();
    std::vector<float> rows;
    rows.reserve(36 * size);
    for (const auto& v : o.views) rows.insert(rows.end(), v.feature.begin(), v.feature.end());
    py::dict f;
    f["source"] = o.features_source;
    f["size"] = size;
    f["views"] = float32Bytes(rows.data(), rows.size());
    d["features"] = f;
  } else {
    d["features"] = py::none();
  }
  // The last action's outcome (None at step 0), as the cmd: protocol's "last" (version 2).
  if (o.last) {
    py::dict last;
    last["target"] = o.last->target;
    last["outcome"] = o.last->outcome;
    last["reason"] = o.last->reason;
    last["off_graph"] = o.last->off_graph;
    last["contacts"] = o.last->contacts;
    last["pose"] = py::make_tuple(o.last->x_m, o.last->y_m, o.last->z_m, o.last->heading_rad);
    // The believed pose when the noise profile lets the agent see it (else None).
    if (const auto& b = o.last->believed) {
      last["believed"] = py::make_tuple(b->x_m, b->y_m, b->z_m, b->heading_rad);
    } else {
      last["believed"] = py::none();
    }
    d["last"] = last;
  } else {
    d["last"] = py::none();
  }
  return d;
}

py::dict actionDict(const bridge::ActionRecord& r) {
  py::dict d;
  d["step"] = r.step;
  d["target"] = r.target;
  d["plan"] = r.plan;
  d["outcome"] = std::string(bridge::actionOutcomeName(r.outcome));
  d["reason"] = r.reason;
  d["localised"] = r.localised;
  d["off_graph"] = r.off_graph;
  d["path_length_m"] = r.path_length_m;
  d["sim_time_s"] = r.sim_time_s;
  d["contacts"] = r.contacts;
  // A move off the graph (docs/eval.md, "Action spaces"), as the record has it.
  if (!r.move.empty()) {
    d["move"] = r.move;
    d["move_heading_rad"] = r.move_heading_rad;
    d["move_distance_m"] = r.move_distance_m;
  }
  return d;
}

// A path argument that may be None (empty) or a str / os.PathLike.
std::string optionalPath(const py::object& p) {
  return p.is_none() ? std::string() : py::str(p).cast<std::string>();
}

// The settings of `navbridge eval` for worlds loaded in Python.
bridge::EvalSettings worldSettings(const Worlds& w) {
  bridge::EvalSettings settings;
  settings.worlds = worldDirsOf(w.path);
  if (settings.worlds.empty()) {
    settings.connectivity = w.path;
    settings.scenes = w.scenes;
  }
  settings.mode = bridge::bridgeModeName(w.mode);
  settings.robot = w.robot;
  return settings;
}

// An images argument (a list of "rgb" and "depth", as the cmd: protocol's hello asks) as
// sim::RenderChannel bits; ValueError naming `where`.images otherwise, or when the observations
// are not rendered.
unsigned imagesArg(const std::vector<std::string>& images, const std::string& where,
                   bool rendered) {
  unsigned channels = 0;
  for (const auto& c : images) {
    if (c == "rgb") {
      channels |= sim::kRgb;
    } else if (c == "depth") {
      channels |= sim::kDepth;
    } else {
      throw InputError(where, "images", "expected a list of \"rgb\" and \"depth\", got " + c);
    }
  }
  if (channels != 0 && !rendered) {
    throw InputError(where, "images",
                     "need rendered observations: observations=\"rendered\" (or render=True)");
  }
  return channels;
}

// An action_space argument: "graph", "lowlevel", "waypoint" or "command"; ValueError naming
// `where`.action_space otherwise.
agent::ActionSpace actionSpaceArg(const std::string& name, const std::string& where) {
  for (const auto space : {agent::ActionSpace::kGraph, agent::ActionSpace::kLowLevel,
                           agent::ActionSpace::kWaypoint, agent::ActionSpace::kCommand}) {
    if (name == agent::actionSpaceName(space)) return space;
  }
  throw InputError(where, "action_space",
                   "expected graph, lowlevel, waypoint or command, got '" + name + "'");
}

// A Python agent's answer in the non-graph `space`: "forward" (a str: the action alone) or a
// dict like the cmd: protocol's reply ({"action": "waypoint", "heading_rad": ..., "distance_m":
// ...}), decoded as that reply is (agent::spaceAction). What is wrong, naming the field, into
// `error`.
agent::Action pythonSpaceAction(agent::ActionSpace space, const py::handle& answer,
                                std::string& error) {
  if (py::isinstance<py::str>(answer)) {
    return agent::spaceAction(
        space, answer.cast<std::string>(), [](const char*) { return agent::ReplyNumber{}; }, error);
  }
  if (!py::isinstance<py::dict>(answer)) {
    error = std::string("expected an action of the ") + agent::actionSpaceName(space) +
            " space: a str or a dict with \"action\"";
    return agent::Action::Stop();
  }
  const py::dict d = py::reinterpret_borrow<py::dict>(answer);
  if (!d.contains("action") || !py::isinstance<py::str>(d["action"])) {
    error = "a dict without an \"action\" str";
    return agent::Action::Stop();
  }
  return agent::spaceAction(
      space, d["action"].cast<std::string>(),
      [&d](const char* field) {
        agent::ReplyNumber n;
        n.present = d.contains(field);
        if (!n.present) return n;
        const py::object v = d[field];
        // A float, an int or what converts like one (numpy's numbers); not a bool.
        if (!py::isinstance<py::bool_>(v) && PyNumber_Check(v.ptr()) &&
            !py::isinstance<py::str>(v)) {
          const double x = PyFloat_AsDouble(v.ptr());
          if (!(x == -1.0 && PyErr_Occurred())) {
            n.value = x;
          } else {
            PyErr_Clear();  // named in the error
          }
        }
        return n;
      },
      error);
}

/// The bridge step by step on one scan.
class Session {
 public:
  Session(const Worlds& worlds, const std::string& scan, int max_actions, double localise_radius_m,
          const std::string& observations, const std::string& features,
          const py::object& render_config, const py::object& feature_file, const std::string& agent,
          const std::string& action_space, const std::vector<std::string>& images)
      : worlds_(worlds.worlds), space_(actionSpaceArg(action_space, "Session")) {
    if (max_actions < 1 || max_actions > 10000) {
      throw InputError(
          "Session", "max_actions",
          "must be 1 to 10000 actions per episode, got " + std::to_string(max_actions));
    }
    if (!(std::isfinite(localise_radius_m) && localise_radius_m > 0.0 &&
          localise_radius_m <= 100.0)) {
      throw InputError("Session", "localise_radius_m",
                       fmt::format("must be in (0, 100] m, got {}", localise_radius_m));
    }
    bridge::BridgeConfig cfg;
    cfg.mode = worlds.mode;
    cfg.max_actions = max_actions;
    cfg.localise_radius_m = localise_radius_m;
    // Observations as eval gives them (bridge/run/eval_setup.h): the same options, checks and
    // messages; `agent` (an --agent spec, optional) decides what eval would for it (a marval:
    // checkpoint's trained views and candidate origin).
    bridge::EvalSettings settings = worldSettings(worlds);
    settings.agent = agent.empty() ? "oracle" : agent;
    settings.observations = observations;
    settings.features = features;
    settings.render_config = optionalPath(render_config);
    settings.feature_file = optionalPath(feature_file);
    settings.max_actions = max_actions;
    sim::BodySpec body;
    const bridge::EvalOptions eo = bridge::evalOptions(settings, body);
    cfg.candidates = eo.bridge.candidates;
    bridge::Episode here;
    here.scan = scan;
    worlds_->graphs().scan(scan);  // InputError for an unknown scan, before anything renders
    cfg.rendering = bridge::observationRendering(settings, {here}, body);
    cfg.image_channels = imagesArg(images, "Session", cfg.rendering != nullptr);
    cfg.lookup = bridge::observationLookup(settings, {here}, worlds_->graphs());
    session_ = std::make_unique<bridge::EmbodiedSession>(worlds_->world(scan), cfg);
  }
  py::dict reset(const bridge::Episode& e, std::uint64_t seed) {
    if (e.path.empty()) throw InputError("reset", "episode.path", "needs at least the start");
    bridge::validateEpisodes({e}, worlds_->graphs());
    {
      py::gil_scoped_release release;
      session_->reset(e, seed, "python", space_);
    }
    return observationDict(session_->observation(), space_);
  }
  bool step(const py::object& action) {
    agent::Action a;
    if (space_ != agent::ActionSpace::kGraph) {
      std::string error;
      a = pythonSpaceAction(space_, action, error);
      if (!error.empty()) {
        throw InputError("step", "action", error + ", got " + py::repr(action).cast<std::string>());
      }
    } else if (py::isinstance<py::str>(action) && action.cast<std::string>() == "stop") {
      a = agent::Action::Stop();
    } else if (py::isinstance<py::int_>(action)) {
      const int k = action.cast<int>();
      const auto n = static_cast<int>(session_->observation().candidates.size());
      if (k < 0 || k >= n)
        throw InputError("step", "action",
                         "candidate " + std::to_string(k) + " of " + std::to_string(n));
      a = agent::Action::MoveTo(k);
    } else {
      throw InputError("step", "action", "expected \"stop\" or a candidate index");
    }
    py::gil_scoped_release release;
    return session_->step(a);
  }
  bool done() const { return session_->done(); }
  py::dict observation() const { return observationDict(session_->observation(), space_); }
  agent::ActionSpace space() const { return space_; }
  py::tuple pose() const {
    const auto& p = session_->pose();
    return py::make_tuple(p.p_W.x(), p.p_W.y(), p.p_W.z(), p.heading_rad);
  }
  py::object lastAction() const {
    const auto* r = session_->lastAction();
    return r ? py::object(actionDict(*r)) : py::object(py::none());
  }
  py::object record() const { return pyJson(bridge::recordToJson(session_->record())); }
  const bridge::EmbodiedSession& embodied() const { return *session_; }

 private:
  std::shared_ptr<const bridge::EvalWorlds> worlds_;
  agent::ActionSpace space_;
  std::unique_ptr<bridge::EmbodiedSession> session_;
};

/// A Gym-style environment over episodes, on one Session per scan (made on the scan's first
/// episode). docs/python.md, "Env".
class Env {
 public:
  Env(const Worlds& worlds, std::vector<bridge::Episode> episodes, int max_actions,
      double localise_radius_m, const std::string& observations, const std::string& features,
      const py::object& render_config, const py::object& feature_file, const std::string& agent,
      std::uint64_t seed, double success_reward, const std::string& action_space,
      std::vector<std::string> images)
      : worlds_(worlds),
        episodes_(std::move(episodes)),
        max_actions_(max_actions),
        localise_radius_m_(localise_radius_m),
        observations_(observations),
        features_(features),
        render_config_(render_config),
        feature_file_(feature_file),
        agent_(agent),
        seed_(seed),
        success_reward_(success_reward),
        action_space_(action_space),
        images_(std::move(images)) {
    actionSpaceArg(action_space, "Env");  // ValueError before anything loads
    if (!(std::isfinite(success_reward) && success_reward >= 0.0 && success_reward <= 1.0e6)) {
      throw InputError("Env", "success_reward",
                       fmt::format("must be in [0, 1e6], got {}", success_reward));
    }
    bridge::validateEpisodes(episodes_, worlds_.worlds->graphs());
    // The options are checked now (a Session of the first scan), not at the first reset.
    if (!episodes_.empty()) session(episodes_.front().scan);
  }

  py::dict reset(const py::object& which) {
    const bridge::Episode* e = nullptr;
    if (which.is_none()) {
      if (episodes_.empty())
        throw InputError("Env.reset", "episode", "the Env has no episodes: pass one");
      e = &episodes_[next_ % episodes_.size()];
      ++next_;
    } else if (py::isinstance<py::int_>(which) && !py::isinstance<py::bool_>(which)) {
      const long long k = which.cast<long long>();
      const auto n = static_cast<long long>(episodes_.size());
      if (k < 0 || k >= n) {
        throw InputError("Env.reset", "episode",
                         fmt::format("index {} out of range: the Env has {} episodes", k, n));
      }
      e = &episodes_[static_cast<std::size_t>(k)];
    } else if (py::isinstance<bridge::Episode>(which)) {
      custom_ = which.cast<bridge::Episode>();
      e = &custom_;
    } else {
      throw InputError("Env.reset", "episode", "expected None, an index or an Episode");
    }
    episode_ = *e;
    current_ = &session(episode_.scan);
    py::dict obs = current_->reset(episode_, bridge::episodeSeed(seed_, episode_.instr_id));
    distance_m_ = goalDistance();
    return withActions(obs);
  }

  py::tuple step(const py::object& action) {
    if (!current_) throw InputError("Env.step", "action", "call reset() first");
    if (current_->done())
      throw InputError("Env.step", "action", "the episode has ended: call reset()");
    const bool graph = current_->space() == agent::ActionSpace::kGraph;
    const auto n = static_cast<int>(current_->embodied().observation().candidates.size());
    // Action n (action_space_n - 1) is STOP too, so that a discrete policy needs no string.
    const bool stop_index = graph && py::isinstance<py::int_>(action) &&
                            !py::isinstance<py::bool_>(action) && action.cast<long long>() == n;
    const bool stop = stop_index ||
                      (py::isinstance<py::str>(action) && action.cast<std::string>() == "stop") ||
                      (py::isinstance<py::dict>(action) &&
                       py::reinterpret_borrow<py::dict>(action).contains("action") &&
                       py::str(action["action"]).cast<std::string>() == "stop");
    const std::size_t actions_before = current_->embodied().record().actions.size();
    current_->step(stop_index ? py::object(py::str("stop")) : action);
    const double before = distance_m_;
    distance_m_ = goalDistance();
    double reward =
        std::isfinite(before) && std::isfinite(distance_m_) ? before - distance_m_ : 0.0;
    const bool done = current_->done();
    const bridge::EpisodeRecord& rec = current_->embodied().record();
    if (done && stop && rec.end == bridge::EpisodeEnd::kStop && rec.discrete.success > 0.5)
      reward += success_reward_;
    py::dict info;
    const bool moved = rec.actions.size() > actions_before;
    info["action"] = moved ? current_->lastAction() : py::object(py::none());
    info["pose"] = current_->pose();
    info["distance_to_goal_m"] = distance_m_;
    info["record"] = done ? current_->record() : py::object(py::none());
    return py::make_tuple(withActions(current_->observation()), reward, done, info);
  }

  std::size_t size() const { return episodes_.size(); }
  py::object episode() const { return current_ ? py::cast(episode_) : py::object(py::none()); }
  Session* session_now() const { return current_; }

 private:
  Session& session(const std::string& scan) {
    auto& s = sessions_[scan];
    if (!s) {
      s = std::make_unique<Session>(worlds_, scan, max_actions_, localise_radius_m_, observations_,
                                    features_, render_config_, feature_file_, agent_, action_space_,
                                    images_);
    }
    return *s;
  }
  // The graph distance from the node the body is localised on to the goal (+inf: unreachable):
  // the observation's node, or once done (the observation is then the last before the end) the
  // record's last localised node.
  double goalDistance() const {
    const bridge::NavGraph& g = worlds_.graph(episode_.scan);
    const bridge::EmbodiedSession& s = current_->embodied();
    const auto here =
        g.find(s.done() && !s.record().discrete_path.empty() ? s.record().discrete_path.back()
                                                             : s.observation().viewpoint_id);
    const auto goal = g.find(episode_.path.back());
    if (!here || !goal) return std::numeric_limits<double>::infinity();
    return g.distance(*here, *goal);
  }
  py::dict withActions(py::dict obs) const {
    obs["episode"] = episode_.instr_id;
    // Graph agents choose among the candidates and STOP; the other spaces have no such count.
    if (obs.contains("candidates")) obs["action_space_n"] = py::len(obs["candidates"]) + 1;
    return obs;
  }

  Worlds worlds_;
  std::vector<bridge::Episode> episodes_;
  int max_actions_;
  double localise_radius_m_;
  std::string observations_, features_;
  py::object render_config_, feature_file_;
  std::string agent_;
  std::uint64_t seed_;
  double success_reward_;
  std::string action_space_;
  std::vector<std::string> images_;
  std::map<std::string, std::unique_ptr<Session>> sessions_;
  Session* current_ = nullptr;
  bridge::Episode episode_, custom_;
  std::size_t next_ = 0;
  double distance_m_ = 0.0;
};

/// The DAgger expert with the graph view it reads (never moved: held by unique_ptr).
struct Expert {
  Expert(const Graph& g, const std::vector<std::string>& reference)
      : owner(g.owner), view(*g.g), expert(view, reference) {}
  std::shared_ptr<const bridge::EvalWorlds> owner;
  bridge::NavGraphView view;
  agent::DaggerExpert expert;
};

// "Type: message" of the Python exception being handled.
std::string pythonErrorText(const py::error_already_set& e) {
  const std::string type = py::str(e.type().attr("__name__")).cast<std::string>();
  const std::string message = py::str(e.value()).cast<std::string>();
  return message.empty() ? type : type + ": " + message;
}

/// An agent::Agent that calls a Python agent: a callable f(obs) -> candidate index | "stop", or
/// an object with act(obs) (and reset(start), called at each episode's start when it has one).
/// Every call holds the GIL, so the workers of a run take turns on it. The Python object is
/// borrowed: run_eval keeps it alive for the run.
class PythonAgent : public agent::Agent {
 public:
  PythonAgent(py::handle target, const std::string& name, const bridge::Episode& episode,
              const std::atomic<bool>* stop, agent::ActionSpace space)
      : target_(target), name_(name), reference_(episode.path), stop_(stop), space_(space) {}

  std::string name() const override { return name_; }
  agent::ActionSpace actionSpace() const override { return space_; }

  void reset(const agent::EpisodeStart& start) override {
    episode_ = start.instr_id;
    py::gil_scoped_acquire gil;
    if (!py::hasattr(target_, "reset")) return;
    py::dict d;
    d["episode"] = start.instr_id;
    d["scan"] = start.scan_id;
    d["instruction"] = start.instruction;
    d["start"] = start.start_viewpoint_id;
    d["heading"] = start.heading_rad;
    d["seed"] = start.seed;
    d["reference"] = reference_;
    call([&] { target_.attr("reset")(d); });
  }

  agent::Action act(const agent::Observation& obs) override {
    if (stop_ && stop_->load()) throw bridge::RunInterrupted("run_eval: interrupted");
    py::gil_scoped_acquire gil;
    py::dict d = observationDict(obs, space_);
    d["episode"] = episode_;
    py::object answer;
    call([&] { answer = py::hasattr(target_, "act") ? target_.attr("act")(d) : target_(d); });
    if (space_ != agent::ActionSpace::kGraph) {
      std::string error;
      const agent::Action a = pythonSpaceAction(space_, answer, error);
      if (error.empty()) return a;
      throw std::runtime_error(fmt::format("agent {} returned {} at step {}: {}", name_,
                                           py::repr(answer).cast<std::string>(), obs.step, error));
    }
    const auto n = static_cast<int>(obs.candidates.size());
    if (py::isinstance<py::str>(answer) && answer.cast<std::string>() == "stop")
      return agent::Action::Stop();
    // An int, or what indexes like one (numpy's integers); not a bool.
    if (PyIndex_Check(answer.ptr()) && !py::isinstance<py::bool_>(answer)) {
      const Py_ssize_t k = PyNumber_AsSsize_t(answer.ptr(), nullptr);
      if (k == -1 && PyErr_Occurred()) PyErr_Clear();  // named in the error below
      if (k >= 0 && k < n) return agent::Action::MoveTo(static_cast<int>(k));
    }
    throw std::runtime_error(fmt::format(
        "agent {} returned {} at step {}: expected \"stop\" or a candidate index in 0..{}", name_,
        py::repr(answer).cast<std::string>(), obs.step, n - 1));
  }

 private:
  // Runs a call into Python: KeyboardInterrupt stops the run, any other exception fails the
  // episode with its type and message.
  template <typename F>
  void call(F&& f) {
    try {
      f();
    } catch (py::error_already_set& e) {
      if (e.matches(PyExc_KeyboardInterrupt)) throw bridge::RunInterrupted("KeyboardInterrupt");
      throw std::runtime_error(pythonErrorText(e));
    }
  }

  py::handle target_;
  std::string name_;
  std::vector<std::string> reference_;
  const std::atomic<bool>* stop_;
  agent::ActionSpace space_;
  std::string episode_;
};

// The name a Python agent is recorded under: python:<qualname> of the function, or of the
// object's type.
std::string pythonAgentName(const py::handle& agent) {
  const py::handle named = py::hasattr(agent, "act") || !py::hasattr(agent, "__qualname__")
                               ? py::handle(py::type::handle_of(agent))
                               : agent;
  return "python:" + py::str(named.attr("__qualname__")).cast<std::string>();
}

// Runs the evaluation on a thread of its own while this (the calling) thread waits without the
// GIL and checks for signals every 100 ms: Ctrl-C (KeyboardInterrupt) sets `stop`, the run ends
// after the episodes in flight, and the KeyboardInterrupt is raised. Other exceptions of the
// run are rethrown here.
bridge::EvalSummary runInterruptibly(const bridge::EvalWorlds& worlds,
                                     const std::vector<bridge::Episode>& episodes,
                                     bridge::EvalOptions& o, const std::string& out_dir,
                                     std::atomic<bool>& stop) {
  o.stop = &stop;
  std::promise<bridge::EvalSummary> promise;
  std::future<bridge::EvalSummary> result = promise.get_future();
  std::thread run([&] {
    try {
      promise.set_value(bridge::runEvaluation(worlds, episodes, o, out_dir));
    } catch (...) {
      promise.set_exception(std::current_exception());
    }
  });
  std::unique_ptr<py::error_already_set> interrupt;
  for (;;) {
    bool ready = false;
    {
      py::gil_scoped_release release;
      ready = result.wait_for(std::chrono::milliseconds(100)) == std::future_status::ready;
    }
    if (ready) break;
    if (!interrupt && PyErr_CheckSignals() != 0) {
      interrupt = std::make_unique<py::error_already_set>();
      stop = true;
    }
  }
  run.join();
  if (interrupt) throw *interrupt;
  try {
    return result.get();
  } catch (const bridge::RunInterrupted& e) {
    // An agent raised KeyboardInterrupt (PythonAgent): raised as such here.
    PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    throw py::error_already_set();
  }
}

// The settings of `navbridge eval` (bridge/run/eval_setup.h), so that run_eval takes every
// option the command line does, with the same checks and messages. `agent` is an --agent spec
// or a Python agent (PythonAgent).
py::object runEval(const Worlds& w, const std::vector<bridge::Episode>& episodes,
                   const py::object& agent, const std::string& out_dir, std::uint64_t seed,
                   int max_episodes, int max_actions, bool resume, const py::object& planner,
                   const py::object& controller, const py::object& noise, int threads,
                   const std::string& shard, bool render, const py::object& render_config,
                   const std::string& features, bool allow_errors, const std::string& observations,
                   const py::object& feature_file, const std::string& candidates,
                   const std::string& action_space, const std::vector<std::string>& images) {
  const agent::ActionSpace space = actionSpaceArg(action_space, "run_eval");
  bridge::EvalSettings settings = worldSettings(w);
  settings.candidates = candidates;
  const bool in_python = !py::isinstance<py::str>(agent);
  if (in_python && !(py::hasattr(agent, "act") || PyCallable_Check(agent.ptr()))) {
    throw InputError("run_eval", "agent",
                     "expected an --agent spec (str), a callable f(obs) or an object with "
                     "act(obs), got " +
                         py::repr(agent).cast<std::string>());
  }
  settings.agent = in_python ? pythonAgentName(agent) : agent.cast<std::string>();
  if (!in_python && space != agent::ActionSpace::kGraph) {
    throw InputError("run_eval", "action_space",
                     "is for Python agents: the agents of an --agent spec have their own space "
                     "(a cmd: agent names it in its hello), got " +
                         action_space + " with " + settings.agent);
  }
  if (space != agent::ActionSpace::kGraph && w.robot.empty()) {
    throw InputError("robot", "",
                     "required for agents of the " + action_space +
                         " action space, in every mode: load the Worlds with a robot");
  }
  settings.observations = observations;
  settings.feature_file = optionalPath(feature_file);
  settings.planner = optionalPath(planner);
  settings.controller = optionalPath(controller);
  settings.noise = optionalPath(noise);
  settings.seed = seed;
  settings.max_episodes = max_episodes;
  settings.max_actions = max_actions;
  settings.threads = threads;
  settings.shard = shard;
  settings.quiet = true;
  settings.render = render;
  settings.render_config = optionalPath(render_config);
  settings.features = features;
  sim::BodySpec body;
  bridge::EvalOptions o = bridge::evalOptions(settings, body);
  o.resume = resume;
  o.bridge.rendering = bridge::observationRendering(settings, episodes, body);
  o.bridge.lookup = bridge::observationLookup(settings, episodes, w.worlds->graphs());
  if (!images.empty()) {
    if (!in_python) {
      throw InputError("run_eval", "images",
                       "is for Python agents: a cmd: agent asks for images in its hello");
    }
    o.bridge.image_channels = imagesArg(images, "run_eval", o.bridge.rendering != nullptr);
  }
  std::atomic<bool> stop{false};
  if (in_python) {
    o.action_space = agent::actionSpaceName(space);
    o.make_agent = [target = py::handle(agent), name = settings.agent, &stop, space](
                       const bridge::Episode& e, const agent::GraphView&) {
      return std::make_unique<PythonAgent>(target, name, e, &stop, space);
    };
  }
  const bridge::EvalSummary s = runInterruptibly(*w.worlds, episodes, o, out_dir, stop);
  // As `navbridge eval` exits 1: everything is written, then errored episodes are an error.
  if (bridge::evalExitStatus(s, allow_errors) != 0)
    throw std::runtime_error(bridge::erroredText(s, allow_errors));
  return pyJson(bridge::evalSummaryJson(s, o));
}

// Floats from bytes (little-endian float32) or str (their base64, as the cmd: protocol sends
// them); ValueError naming `field` otherwise.
std::vector<float> floatsOf(const py::handle& value, const std::string& field) {
  std::optional<std::vector<float>> out;
  if (py::isinstance<py::bytes>(value)) {
    const std::string raw = value.cast<std::string>();
    out = floatsFromLittleEndian(std::vector<std::uint8_t>(raw.begin(), raw.end()));
  } else if (py::isinstance<py::str>(value)) {
    out = float32FromBase64(value.cast<std::string>());
  } else {
    throw InputError("MarvalPolicy.act", field,
                     "expected bytes of little-endian float32 or their base64 (str)");
  }
  if (!out) throw InputError("MarvalPolicy.act", field, "not whole float32 values (or not base64)");
  return *out;
}

template <typename T>
T itemOf(const py::dict& d, const char* key, const std::string& where) {
  if (!d.contains(key)) throw InputError("MarvalPolicy", where + "." + key, "missing");
  try {
    return d[key].cast<T>();
  } catch (const py::cast_error&) {
    throw InputError("MarvalPolicy", where + "." + key, "has the wrong type");
  }
}

/// The MARVAL policy of a checkpoint acting on observation dicts (Session's, or the cmd:
/// protocol's step messages): the built-in marval: agent, fed only what an external agent is
/// sent. libtorch is loaded on the first MarvalPolicy, not at import.
class MarvalPolicy {
 public:
  explicit MarvalPolicy(const std::string& checkpoint) {
    const auto& lib = agent::marval::marvalLibrary();
    policy_ = lib.load_policy(checkpoint);
    // As the marval: agent of eval: one thread each, which also makes its logits the same.
    lib.set_compute_threads(1, 1);
    agent_ = lib.make_agent(policy_);
    spec_ = "marval:" + checkpoint;
  }
  void reset(const py::dict& start) {
    agent::EpisodeStart e;
    e.instr_id = start.contains("episode") ? py::str(start["episode"]).cast<std::string>() : "";
    e.scan_id = start.contains("scan") ? py::str(start["scan"]).cast<std::string>() : "";
    e.instruction = itemOf<std::string>(start, "instruction", "reset");
    e.start_viewpoint_id =
        start.contains("start") ? py::str(start["start"]).cast<std::string>() : "";
    e.heading_rad = start.contains("heading") ? start["heading"].cast<double>() : 0.0;
    e.seed = start.contains("seed") ? start["seed"].cast<std::uint64_t>() : 0;
    std::lock_guard<std::mutex> lock(mutex_);
    agent_->reset(e);
    started_ = true;
  }
  py::object act(const py::dict& d) {
    if (!started_) throw InputError("MarvalPolicy.act", "", "call reset() first");
    agent::Observation obs;
    obs.step = itemOf<int>(d, "step", "observation");
    obs.viewpoint_id = itemOf<std::string>(d, "viewpoint", "observation");
    obs.heading_rad = itemOf<double>(d, "heading", "observation");
    obs.elevation_rad = itemOf<double>(d, "elevation", "observation");
    if (!d.contains("features") || d["features"].is_none()) {
      throw InputError("MarvalPolicy.act", "features",
                       "missing: the observation has no features (observations \"none\"; a "
                       "cmd: agent asks with \"features\": true in its hello)");
    }
    const py::dict f = d["features"].cast<py::dict>();
    const int size = itemOf<int>(f, "size", "features");
    const std::vector<float> rows = floatsOf(f["views"], "features.views");
    if (size <= 0 || rows.size() != static_cast<std::size_t>(36 * size)) {
      throw InputError("MarvalPolicy.act", "features.views",
                       fmt::format("has {} floats, expected 36 x {}", rows.size(), size));
    }
    obs.views.resize(36);
    for (int k = 0; k < 36; ++k) {
      agent::View& v = obs.views[static_cast<std::size_t>(k)];
      bridge::setViewDirection(k, obs.heading_rad, obs.elevation_rad, v);
      v.feature.assign(rows.begin() + k * size, rows.begin() + (k + 1) * size);
    }
    // The candidates' absolute directions and bins as the bridge computes them
    // (bridge::observeCandidates), from what the message gives.
    for (const auto& item : itemOf<py::list>(d, "candidates", "observation")) {
      const py::dict cd = item.cast<py::dict>();
      agent::Candidate c;
      c.viewpoint_id = itemOf<std::string>(cd, "viewpoint", "candidate");
      c.rel_heading_rad = itemOf<double>(cd, "heading", "candidate");
      c.rel_elevation_rad = itemOf<double>(cd, "elevation", "candidate");
      c.distance_m = itemOf<double>(cd, "distance", "candidate");
      c.heading_rad = wrapTwoPi(obs.heading_rad + c.rel_heading_rad);
      c.elevation_rad = c.rel_elevation_rad + obs.elevation_rad;
      c.direction_bin = agent::directionBin(c.heading_rad, c.elevation_rad);
      c.rel_direction_bin = agent::directionBin(c.rel_heading_rad, c.rel_elevation_rad);
      if (!cd.contains("feature"))
        throw InputError("MarvalPolicy.act", "candidate.feature", "missing");
      c.feature = floatsOf(cd["feature"], "candidate.feature");
      obs.candidates.push_back(std::move(c));
    }
    agent::Action a;
    {
      // The model runs without the GIL; the agent's state (its history) is one episode's, so
      // calls from several Python threads on one policy take turns.
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      a = agent_->act(obs);
    }
    return a.stop ? py::object(py::str("stop")) : py::object(py::int_(a.candidate));
  }
  const std::string& spec() const { return spec_; }
  py::dict views() const {
    const auto& fs = agent::marval::marvalLibrary().policy_features(*policy_);
    py::dict d;
    d["extractor"] = fs.extractor;
    d["width"] = fs.width;
    d["height"] = fs.height;
    d["vfov_deg"] = fs.vfov_deg;
    d["camera_height_m"] = fs.camera_height_m;
    d["candidates"] = fs.candidates;
    return d;
  }

 private:
  std::shared_ptr<const agent::marval::Policy> policy_;
  std::unique_ptr<agent::Agent> agent_;
  std::string spec_;
  std::mutex mutex_;  // reset and act of one policy, one at a time
  bool started_ = false;
};

}  // namespace
}  // namespace navbridge::python

PYBIND11_MODULE(navbridge, m) {
  namespace py = pybind11;
  using namespace navbridge;
  using namespace navbridge::python;
  m.doc() = "navbridge: worlds, robots, the bridge step by step, evaluation. See docs/python.md.";
  registerExceptions(m);

  m.def(
      "load_robot",
      [](const std::string& path) {
        const sim::BodySpec b = sim::loadBodySpec(path);
        py::dict d;
        d["name"] = b.name;
        d["radius_m"] = b.radius_m;
        d["height_m"] = b.height_m;
        d["mass_kg"] = b.mass_kg;
        d["max_step_height_m"] = b.max_step_height_m;
        d["max_slope_rad"] = b.max_slope_rad;
        d["max_linear_velocity_mps"] = b.max_linear_velocity_mps;
        d["max_angular_velocity_radps"] = b.max_angular_velocity_radps;
        d["camera_height_m"] = b.camera_height_m;
        return d;
      },
      py::arg("path"), "A robot spec (configs/robots/*.yaml) as a dict.");

  py::class_<bridge::Episode>(m, "Episode")
      .def(py::init<>())
      .def_readwrite("instr_id", &bridge::Episode::instr_id)
      .def_readwrite("path_id", &bridge::Episode::path_id)
      .def_readwrite("scan", &bridge::Episode::scan)
      .def_readwrite("path", &bridge::Episode::path)
      .def_readwrite("heading", &bridge::Episode::heading_rad)
      .def_readwrite("instruction", &bridge::Episode::instruction)
      .def("__repr__", [](const bridge::Episode& e) { return "<Episode " + e.instr_id + ">"; });
  m.def("load_episodes", &bridge::loadEpisodes, py::arg("path"),
        "Episodes of an R2R JSON / RxR JSON or JSON Lines file.");
  m.def(
      "world_episodes",
      [](const std::string& world_dir, const std::string& set) {
        bridge::WorldLoadOptions wo;
        wo.load_mesh = false;
        return bridge::loadEpisodes(bridge::loadWorld(world_dir, wo).episodesPath(set));
      },
      py::arg("world"), py::arg("set"), "The episode set `set` of a world folder.");

  py::class_<Graph>(m, "Graph")
      .def_property_readonly("scan", [](const Graph& g) { return g.g->scanId(); })
      .def("__len__", [](const Graph& g) { return g.g->size(); })
      .def("viewpoints",
           [](const Graph& g) {
             std::vector<std::string> out;
             for (int i = 0; i < g.g->size(); ++i) out.push_back(g.g->viewpointId(i));
             return out;
           })
      .def("included",
           [](const Graph& g, const std::string& id) { return g.g->included(g.index(id)); })
      .def("neighbours",
           [](const Graph& g, const std::string& id) {
             std::vector<std::string> out;
             for (int j : g.g->neighbours(g.index(id))) out.push_back(g.g->viewpointId(j));
             return out;
           })
      .def("position",
           [](const Graph& g, const std::string& id) {
             const auto& p = g.g->position(g.index(id));
             return py::make_tuple(p.x(), p.y(), p.z());
           })
      .def("distance", [](const Graph& g, const std::string& a,
                          const std::string& b) { return g.g->distance(g.index(a), g.index(b)); })
      .def("shortest_path",
           [](const Graph& g, const std::string& a, const std::string& b) {
             std::vector<std::string> out;
             for (int i : g.g->shortestPath(g.index(a), g.index(b)))
               out.push_back(g.g->viewpointId(i));
             return out;
           })
      .def(
          "score",
          [](const Graph& g, const std::vector<std::string>& reference,
             const std::vector<std::string>& path, double success_distance_m) {
            // Bad arguments raise ValueError (InputError) here: the metrics abort on them.
            if (reference.empty()) {
              throw InputError("score", "reference",
                               "is empty, expected the reference path's viewpoints (at least one)");
            }
            if (path.empty()) {
              throw InputError("score", "path",
                               "is empty, expected the predicted path's viewpoints (at least the "
                               "start)");
            }
            if (!(success_distance_m >= 0.0 && success_distance_m <= 1.0e5)) {
              throw InputError(
                  "score", "success_distance_m",
                  "expected a distance in [0, 1e5] m, got " + std::to_string(success_distance_m));
            }
            std::vector<int> r, p;
            for (const auto& id : reference) r.push_back(g.index(id));
            for (const auto& id : path) p.push_back(g.index(id));
            bridge::MetricOptions mo;
            mo.success_distance_m = success_distance_m;
            const bridge::EpisodeMetrics e = bridge::scoreEpisode(*g.g, r, p, mo);
            py::dict d;
            d["trajectory_length"] = e.trajectory_length;
            d["navigation_error"] = e.navigation_error;
            d["oracle_error"] = e.oracle_error;
            d["success"] = e.success;
            d["oracle_success"] = e.oracle_success;
            d["spl"] = e.spl;
            d["ndtw"] = e.ndtw;
            d["sdtw"] = e.sdtw;
            d["cls"] = e.cls;
            d["steps"] = e.steps;
            return d;
          },
          py::arg("reference"), py::arg("path"), py::arg("success_distance_m") = 3.0,
          "The official metrics of a predicted viewpoint path against a reference.");

  py::class_<Worlds>(m, "Worlds")
      .def(py::init(&loadWorlds), py::arg("path"), py::arg("mode") = "teleport",
           py::arg("robot") = "", py::arg("scenes") = "",
           "Worlds from a world folder, a folder of worlds or a connectivity folder; meshes are "
           "loaded for kinematic and physics modes (which need a robot YAML).")
      .def_property_readonly("mode", [](const Worlds& w) { return bridge::bridgeModeName(w.mode); })
      .def("scans", [](const Worlds& w) { return w.worlds->graphs().scanIds(); })
      .def("graph", [](const Worlds& w, const std::string& scan) {
        return Graph{w.worlds, &w.graph(scan)};
      });

  py::class_<Session>(m, "Session")
      .def(py::init<const Worlds&, const std::string&, int, double, const std::string&,
                    const std::string&, const py::object&, const py::object&, const std::string&,
                    const std::string&, const std::vector<std::string>&>(),
           py::arg("worlds"), py::arg("scan"), py::arg("max_actions") = 30,
           py::arg("localise_radius_m") = 1.0, py::arg("observations") = "",
           py::arg("features") = "", py::arg("render_config") = py::none(),
           py::arg("feature_file") = py::none(), py::arg("agent") = "",
           py::arg("action_space") = "graph", py::arg("images") = std::vector<std::string>{},
           "The bridge step by step. observations: none, rendered or lookup (eval's\n"
           "--observations; features, render_config, feature_file as eval's); agent: an --agent\n"
           "spec whose needs decide the defaults as in eval (marval:CKPT: its trained views);\n"
           "action_space: graph, lowlevel, waypoint or command; images: [\"rgb\", \"depth\"],\n"
           "the egocentric view in every observation (rendered observations; docs/python.md).")
      .def("reset", &Session::reset, py::arg("episode"), py::arg("seed") = 1,
           "Starts an episode; returns the first observation (a dict).")
      .def("step", &Session::step, py::arg("action"),
           "\"stop\" or a candidate index (graph), or a move of the Session's action_space\n"
           "(\"forward\", {\"action\": \"waypoint\", ...}); returns False once the episode has\n"
           "ended.")
      .def_property_readonly("done", &Session::done)
      .def_property_readonly("observation", &Session::observation)
      .def_property_readonly("pose", &Session::pose)
      .def_property_readonly("last_action", &Session::lastAction)
      .def("record", &Session::record, "The episode record (docs/eval.md), final once done.");

  py::class_<Env>(m, "Env")
      .def(py::init<const Worlds&, std::vector<bridge::Episode>, int, double, const std::string&,
                    const std::string&, const py::object&, const py::object&, const std::string&,
                    std::uint64_t, double, const std::string&, std::vector<std::string>>(),
           py::arg("worlds"), py::arg("episodes"), py::arg("max_actions") = 30,
           py::arg("localise_radius_m") = 1.0, py::arg("observations") = "",
           py::arg("features") = "", py::arg("render_config") = py::none(),
           py::arg("feature_file") = py::none(), py::arg("agent") = "", py::arg("seed") = 1,
           py::arg("success_reward") = 2.0, py::arg("action_space") = "graph",
           py::arg("images") = std::vector<std::string>{},
           "A Gym-style environment over episodes (Session's options; docs/python.md, Env).")
      .def("reset", &Env::reset, py::arg("episode") = py::none(),
           "Starts an episode (None: the next in order, an index, or an Episode); returns the\n"
           "first observation.")
      .def("step", &Env::step, py::arg("action"),
           "A candidate index, action_space_n - 1 or \"stop\"; returns (obs, reward, done, info).")
      .def("__len__", &Env::size)
      .def_property_readonly("episode", &Env::episode, "The episode in progress (or last run).")
      .def_property_readonly(
          "session", [](const Env& e) { return e.session_now(); },
          py::return_value_policy::reference_internal,
          "The Session of the episode in progress (None before the first reset).");

  m.def("run_eval", &runEval, py::arg("worlds"), py::arg("episodes"),
        py::arg("agent") = py::str("oracle"), py::arg("out"), py::arg("seed") = 1,
        py::arg("max_episodes") = -1, py::arg("max_actions") = 30, py::arg("resume") = false,
        py::arg("planner") = py::none(), py::arg("controller") = py::none(),
        py::arg("noise") = py::none(), py::arg("threads") = 0, py::arg("shard") = "",
        py::arg("render") = false, py::arg("render_config") = py::none(), py::arg("features") = "",
        py::arg("allow_errors") = false, py::arg("observations") = "",
        py::arg("feature_file") = py::none(), py::arg("candidates") = "",
        py::arg("action_space") = "graph", py::arg("images") = std::vector<std::string>{},
        "navbridge eval: writes OUT/episodes.jsonl and OUT/summary.json; returns the summary.\n"
        "agent: an --agent spec, a callable f(obs) -> index | 'stop', or an object with\n"
        "act(obs) and optionally reset(start) (called holding the GIL; docs/python.md).\n"
        "action_space (Python agents): graph, or lowlevel, waypoint or command, whose agents\n"
        "answer 'forward', 'turn_left', 'turn_right', 'stop' or a dict like the cmd: protocol's\n"
        "reply ({'action': 'waypoint', 'heading_rad': H, 'distance_m': D}); images (Python\n"
        "agents, rendered runs): ['rgb', 'depth'], the egocentric view in every obs.\n"
        "Raises RuntimeError (after writing both) when an episode errored, unless allow_errors.\n"
        "The worlds give the mode and robot; the other settings are eval's options of the same\n"
        "names (planner, controller, noise: settings files; shard 'i/K'; observations, render,\n"
        "render_config, features, feature_file: what agents see; candidates: where they are\n"
        "measured from). docs/python.md.");

  py::class_<MarvalPolicy>(m, "MarvalPolicy")
      .def(py::init<const std::string&>(), py::arg("checkpoint"),
           "A MARVAL checkpoint (navbridge train) acting on observation dicts; loads libtorch.")
      .def("reset", &MarvalPolicy::reset, py::arg("start"),
           "Starts an episode: a dict with 'instruction' (the cmd: protocol's reset message).")
      .def("act", &MarvalPolicy::act, py::arg("observation"),
           "A Session observation dict or a cmd: step message with features; returns a\n"
           "candidate index or 'stop'.")
      .def_property_readonly("agent", &MarvalPolicy::spec, "The --agent spec of the checkpoint.")
      .def_property_readonly("views", &MarvalPolicy::views,
                             "How the checkpoint's training views were rendered.");
  m.def(
      "read_results",
      [](const std::string& run_dir) {
        const std::string text = readFileText(run_dir + "/episodes.jsonl");
        const std::string path = run_dir + "/episodes.jsonl";
        py::list records;
        forEachNonBlankLine(text, [&](std::string_view line, int line_no) {
          const std::string text_line(line);
          parseJson(text_line, path + ": line " + std::to_string(line_no));  // names a bad line
          records.append(pyJson(text_line));
        });
        return records;
      },
      py::arg("run"), "The episode records of a run folder (RUN/episodes.jsonl), as dicts.");

  py::class_<Expert>(m, "DaggerExpert")
      .def(py::init([](const Graph& g, const std::vector<std::string>& reference) {
             return std::make_unique<Expert>(g, reference);
           }),
           py::arg("graph"), py::arg("reference"))
      .def_property_readonly("reference_is_shortest",
                             [](const Expert& e) { return e.expert.referenceIsShortest(); })
      .def(
          "next_action",
          [](const Expert& e, const std::string& current) {
            const agent::ExpertAction a = e.expert.nextAction(current);
            py::dict d;
            d["case"] = agent::expertCaseName(a.kase);
            d["next"] = a.next.empty() ? py::object(py::none()) : py::object(py::str(a.next));
            d["toward"] = a.toward;
            return d;
          },
          py::arg("current"),
          "MARVAL's DAgger expert action from `current`: {case, next (None = stop), toward}.");
}
