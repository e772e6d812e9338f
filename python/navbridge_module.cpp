// The `navbridge` Python module: worlds and robots, the bridge step by step (EmbodiedSession),
// evaluation runs and their results, scoring, and the DAgger expert. docs/python.md.

#include <fmt/format.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/dagger_expert.h"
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

py::dict observationDict(const agent::Observation& o) {
  py::dict d;
  d["step"] = o.step;
  d["viewpoint"] = o.viewpoint_id;
  d["heading"] = o.heading_rad;
  d["elevation"] = o.elevation_rad;
  py::list cands;
  for (const auto& c : o.candidates) {
    py::dict cd;
    cd["viewpoint"] = c.viewpoint_id;
    cd["heading"] = c.rel_heading_rad;
    cd["elevation"] = c.rel_elevation_rad;
    cd["distance"] = c.distance_m;
    cands.append(cd);
  }
  d["candidates"] = cands;
  // The last action's outcome (None at step 0), as the cmd: protocol's "last" (version 2).
  if (o.last) {
    py::dict last;
    last["target"] = o.last->target;
    last["outcome"] = o.last->outcome;
    last["reason"] = o.last->reason;
    last["off_graph"] = o.last->off_graph;
    last["contacts"] = o.last->contacts;
    last["pose"] = py::make_tuple(o.last->x_m, o.last->y_m, o.last->z_m, o.last->heading_rad);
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
  return d;
}

/// The bridge step by step on one scan.
class Session {
 public:
  Session(const Worlds& worlds, const std::string& scan, int max_actions, double localise_radius_m)
      : worlds_(worlds.worlds) {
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
    session_ = std::make_unique<bridge::EmbodiedSession>(worlds_->world(scan), cfg);
  }
  py::dict reset(const bridge::Episode& e, std::uint64_t seed) {
    if (e.path.empty()) throw InputError("reset", "episode.path", "needs at least the start");
    bridge::validateEpisodes({e}, worlds_->graphs());
    {
      py::gil_scoped_release release;
      session_->reset(e, seed, "python");
    }
    return observationDict(session_->observation());
  }
  bool step(const py::object& action) {
    agent::Action a;
    if (py::isinstance<py::str>(action) && action.cast<std::string>() == "stop") {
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
  py::dict observation() const { return observationDict(session_->observation()); }
  py::tuple pose() const {
    const auto& p = session_->pose();
    return py::make_tuple(p.p_W.x(), p.p_W.y(), p.p_W.z(), p.heading_rad);
  }
  py::object lastAction() const {
    const auto* r = session_->lastAction();
    return r ? py::object(actionDict(*r)) : py::object(py::none());
  }
  py::object record() const { return pyJson(bridge::recordToJson(session_->record())); }

 private:
  std::shared_ptr<const bridge::EvalWorlds> worlds_;
  std::unique_ptr<bridge::EmbodiedSession> session_;
};

/// The DAgger expert with the graph view it reads (never moved: held by unique_ptr).
struct Expert {
  Expert(const Graph& g, const std::vector<std::string>& reference)
      : owner(g.owner), view(*g.g), expert(view, reference) {}
  std::shared_ptr<const bridge::EvalWorlds> owner;
  bridge::NavGraphView view;
  agent::DaggerExpert expert;
};

// A path argument that may be None (empty) or a str / os.PathLike.
std::string optionalPath(const py::object& p) {
  return p.is_none() ? std::string() : py::str(p).cast<std::string>();
}

// The settings of `navbridge eval` (bridge/run/eval_setup.h), so that run_eval takes every
// option the command line does, with the same checks and messages.
py::object runEval(const Worlds& w, const std::vector<bridge::Episode>& episodes,
                   const std::string& agent, const std::string& out_dir, std::uint64_t seed,
                   int max_episodes, int max_actions, bool resume, const py::object& planner,
                   const py::object& controller, const py::object& noise, int threads,
                   const std::string& shard, bool render, const py::object& render_config,
                   const std::string& features, bool allow_errors) {
  bridge::EvalSettings settings;
  settings.worlds = worldDirsOf(w.path);
  if (settings.worlds.empty()) {
    settings.connectivity = w.path;
    settings.scenes = w.scenes;
  }
  settings.agent = agent;
  settings.mode = bridge::bridgeModeName(w.mode);
  settings.robot = w.robot;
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
  bridge::EvalSummary s;
  {
    py::gil_scoped_release release;
    s = bridge::runEvaluation(*w.worlds, episodes, o, out_dir);
  }
  // As `navbridge eval` exits 1: everything is written, then errored episodes are an error.
  if (bridge::evalExitStatus(s, allow_errors) != 0)
    throw std::runtime_error(bridge::erroredText(s, allow_errors));
  return pyJson(bridge::evalSummaryJson(s, o));
}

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
      .def(py::init<const Worlds&, const std::string&, int, double>(), py::arg("worlds"),
           py::arg("scan"), py::arg("max_actions") = 30, py::arg("localise_radius_m") = 1.0)
      .def("reset", &Session::reset, py::arg("episode"), py::arg("seed") = 1,
           "Starts an episode; returns the first observation (a dict).")
      .def("step", &Session::step, py::arg("action"),
           "\"stop\" or a candidate index; returns False once the episode has ended.")
      .def_property_readonly("done", &Session::done)
      .def_property_readonly("observation", &Session::observation)
      .def_property_readonly("pose", &Session::pose)
      .def_property_readonly("last_action", &Session::lastAction)
      .def("record", &Session::record, "The episode record (docs/eval.md), final once done.");

  m.def("run_eval", &runEval, py::arg("worlds"), py::arg("episodes"), py::arg("agent") = "oracle",
        py::arg("out"), py::arg("seed") = 1, py::arg("max_episodes") = -1,
        py::arg("max_actions") = 30, py::arg("resume") = false, py::arg("planner") = py::none(),
        py::arg("controller") = py::none(), py::arg("noise") = py::none(), py::arg("threads") = 0,
        py::arg("shard") = "", py::arg("render") = false, py::arg("render_config") = py::none(),
        py::arg("features") = "", py::arg("allow_errors") = false,
        "navbridge eval: writes OUT/episodes.jsonl and OUT/summary.json; returns the summary.\n"
        "Raises RuntimeError (after writing both) when an episode errored, unless allow_errors.\n"
        "The worlds give the mode and robot; the other settings are eval's options of the same\n"
        "names (planner, controller, noise: settings files; shard 'i/K'; render, render_config,\n"
        "features: rendered observations). docs/python.md.");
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
