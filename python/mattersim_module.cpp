// The `MatterSim` Python module: MatterSim's batched v0.2 API and its unbatched v0.1 API with
// their exact semantics in teleport mode, over bridge::GraphSim; plus setEmbodiment(), which
// runs the same agent loop on a robot body (kinematic or physics) through python/embodiment.h,
// a library loaded only then (and for navbridge world folders). docs/python.md describes it.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bridge/graph/graph_sim.h"
#include "python/common.h"
#include "python/embodiment.h"
#include "python/world_dirs.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"

namespace navbridge::python {
namespace {

namespace py = pybind11;
using bridge::GraphSim;
using bridge::GraphSimConfig;
using bridge::NavGraph;
using bridge::NavGraphSet;
using bridge::SimState;
using bridge::ViewPoint;

constexpr double kHeadingIncrement = kTwoPi / 12.0;
constexpr double kElevationIncrement = kPi / 6.0;

/// A ViewPoint as Python sees it. As in MatterSim v0.2 (shared ViewpointPtr), each observation
/// has its own ViewPoint objects, and the one an action moves to becomes the next observation's
/// location, its rel_* set to 0 (so a list an agent kept sees that entry's rel_* zeroed).
struct PyViewPoint {
  std::string viewpointId;
  int ix = 0;
  double x = 0, y = 0, z = 0, rel_heading = 0, rel_elevation = 0, rel_distance = 0;
};

py::object toPy(const ViewPoint& v) {
  return py::cast(PyViewPoint{v.viewpointId(), v.ix, v.x, v.y, v.z, v.rel_heading, v.rel_elevation,
                              v.rel_distance});
}

/// An image as MatterSim's cv::Mat shows it to Python: rows x cols x channels through the
/// buffer protocol (`np.array(state.rgb, copy=False)`, or memoryview without numpy), uint8
/// BGR or uint16 depth, sharing the rendered pixels.
struct PyMat {
  std::shared_ptr<CameraImages> images;
  bool depth = false;
  int rows() const { return images->height; }
  int cols() const { return images->width; }
  int channels() const { return depth ? 1 : 3; }
  void* data() const {
    return depth ? static_cast<void*>(images->depth.data())
                 : static_cast<void*>(images->bgr.data());
  }
};

/// One observation's camera images: the camera settings when the observation began, its pose
/// once its view is built; rendered on the first access of rgb or depth and shared by every
/// view of the observation (the live state, v0.1 copies).
struct ObservationImages {
  CameraRequest request;
  bool posed = false;
  std::shared_ptr<CameraImages> images;  // null until rendered
};

/// Embodied extras of one agent.
struct EmbodiedExtras {
  double pose[4] = {0, 0, 0, 0};  // true floor point x, y, z and body heading
  double camera_height_m = 0.0;   // the body's camera above the floor point
  std::string outcome;            // last move's outcome ("" before any)
  std::string reason;
  bool off_graph = false;
  bool ended = false;             // the body's episode ended (max actions, fell, error)
  std::vector<int> candidate_of;  // navigableLocations[k] -> observation candidate (k >= 1)
};

/// One agent's observation as Python objects: built once per observation (on first access) and
/// shared by every access until the next newEpisode / makeAction, so the navigableLocations
/// lists an agent keeps are frozen at observation time and `location` is their first entry.
struct StateView {
  std::string scanId;
  int step = 0;
  double heading = 0, elevation = 0;
  int viewIndex = 0;
  py::list navigable;  // of PyViewPoint; [0] is the location
  EmbodiedExtras extras;
  std::shared_ptr<ObservationImages> images;
};

/// Everything a Simulator owns; SimState proxies share it so they stay valid.
struct Impl {
  // Settings (MatterSim's defaults, spec §2.1).
  GraphSimConfig config;
  std::string nav_graph_path = "./connectivity";
  std::string dataset_path = "./data/v1/scans/";
  bool rendering = true, depth = false, preload = false;
  int cache_size = 200;
  // Embodiment (setEmbodiment; the paths are filled in at load).
  EmbodimentOptions body_options{"teleport", "", "", 1000, "", "", 1};
  // setEmbodiment's new_episode_moves: an embodied newEpisode to a node the body can reach on
  // its scan drives there (docs/python.md).
  bool new_episode_moves = true;
  // Runtime. The graphs are either `teleport_graphs` (a connectivity folder in teleport mode) or
  // the bodies' (`body`, from the embodiment library).
  bool initialized = false;
  std::shared_ptr<const NavGraphSet> teleport_graphs;
  std::unique_ptr<Embodiment> body;
  std::unique_ptr<GraphSim> sim;  // teleport
  std::vector<SimState> emb_states;
  std::vector<EmbodiedExtras> extras;
  std::vector<py::object> proxies;
  bool episode_started = false;
  // The v0.1 API (init(), scalar calls, getState() of one frozen state): chosen by init() or by
  // a scalar newEpisode before any initialisation.
  bool v01 = false;
  // Observation cache: views[a] is agent a's current observation once built (reset by every
  // state change); moved_to[a] is the ViewPoint the last action moved agent a to (null if
  // none), which becomes the next observation's location.
  std::vector<std::shared_ptr<StateView>> views;
  std::vector<py::object> moved_to;
  // Camera images: shots[a] is agent a's current observation's, made by every state change (null
  // with rendering off); the renderer comes from the embodiment library on the first image.
  std::vector<std::shared_ptr<ObservationImages>> shots;
  std::unique_ptr<SceneImages> scene_images;
  long images_rendered = 0;

  bool embodied() const { return body_options.mode != "teleport"; }
  const NavGraphSet& graphs() const { return body ? body->graphs() : *teleport_graphs; }
  std::size_t batch() const { return static_cast<std::size_t>(config.batch_size); }
  const SimState& state(std::size_t a) const {
    return embodied() ? emb_states[a] : sim->getState()[a];
  }

  /// Agent a's observation as Python objects; `fresh` builds new ones (v0.1's getState()
  /// copies) instead of the shared per-observation view.
  std::shared_ptr<StateView> view(std::size_t a, bool fresh = false) {
    if (!fresh && views[a]) return views[a];
    const SimState& s = state(a);
    auto v = std::make_shared<StateView>();
    v->scanId = s.scanId;
    v->step = s.step;
    v->heading = s.heading;
    v->elevation = s.elevation;
    v->viewIndex = s.viewIndex;
    for (std::size_t k = 0; k < s.navigableLocations.size(); ++k) {
      const ViewPoint& vp = s.navigableLocations[k];
      // The location is the ViewPoint the last action moved to, when it still is.
      if (k == 0 && !fresh && moved_to[a] && moved_to[a].cast<PyViewPoint&>().ix == vp.ix) {
        zeroRel(moved_to[a]);
        v->navigable.append(moved_to[a]);
      } else {
        v->navigable.append(toPy(vp));
      }
    }
    if (embodied()) v->extras = extras[a];  // teleport: none (the pose is derived on access)
    v->images = shots[a];
    if (v->images && !v->images->posed) poseCamera(s, v->extras, *v->images);
    if (!fresh) views[a] = v;
    return v;
  }

  /// The camera of observation `s`: teleport, the location's graph camera (MatterSim's float32
  /// position) as its floor point plus the node's camera height, which is state.pose; embodied,
  /// the body's true floor point plus the body's camera height. Heading and elevation are the
  /// state's (the camera's).
  void poseCamera(const SimState& s, const EmbodiedExtras& ex, ObservationImages& shot) const {
    CameraRequest& r = shot.request;
    r.scan = s.scanId;
    if (embodied()) {
      for (int i = 0; i < 3; ++i) r.p_W_floor[i] = ex.pose[i];
      r.camera_height_m = ex.camera_height_m;
    } else {
      const ViewPoint& loc = s.location;
      r.camera_height_m = graphs().scan(s.scanId).record(loc.ix).height;
      r.p_W_floor[0] = loc.x;
      r.p_W_floor[1] = loc.y;
      r.p_W_floor[2] = loc.z - r.camera_height_m;
    }
    r.heading_rad = s.heading;
    r.elevation_rad = s.elevation;
    shot.posed = true;
  }

  /// A new observation's images: the camera settings now (none with rendering off).
  std::shared_ptr<ObservationImages> newShot() const {
    if (!rendering) return nullptr;
    auto shot = std::make_shared<ObservationImages>();
    shot->request.width = config.camera_width_px;
    shot->request.height = config.camera_height_px;
    shot->request.vfov_rad = config.vfov_rad;
    shot->request.depth = depth;
    return shot;
  }

  /// The observation's image (depth or rgb): None with rendering off (and depth with depth
  /// off), as in MatterSim; else rendered once.
  py::object image(ObservationImages* observation, bool want_depth) {
    if (!observation || (want_depth && !observation->request.depth)) return py::none();
    ObservationImages& shot = *observation;
    if (!shot.images) {
      if (!scene_images) {
        EmbodimentOptions o;
        o.nav_graph_path = nav_graph_path;
        o.dataset_path = dataset_path;
        scene_images = embodimentLibrary().makeImages(o);
      }
      auto images = std::make_shared<CameraImages>();
      scene_images->render(shot.request, *images);
      shot.images = std::move(images);
      ++images_rendered;
    }
    return py::cast(PyMat{shot.images, want_depth});
  }

  static void zeroRel(const py::object& o) {
    auto& vp = o.cast<PyViewPoint&>();
    vp.rel_heading = vp.rel_elevation = vp.rel_distance = 0.0;
  }

  /// Before an action: the ViewPoint object each agent moves to (MatterSim sets its rel_* to 0
  /// and makes it the new location), when the agent's observation was built. A body's move may
  /// end elsewhere: embodied, the entry is zeroed only when it does become the location.
  void prepareMoves(const std::vector<int>& indices, bool zero_now) {
    for (std::size_t a = 0; a < batch(); ++a) {
      moved_to[a] = py::object();
      if (!views[a]) continue;
      const py::list& nav = views[a]->navigable;
      const auto k = static_cast<std::size_t>(indices[a]);
      if (k >= nav.size()) continue;
      moved_to[a] = nav[k];
      if (zero_now) zeroRel(moved_to[a]);
    }
  }

  /// After any state change.
  void changed() {
    for (auto& v : views) v.reset();
    for (auto& shot : shots) shot = newShot();
  }
};

/// Reference to one agent's state: live in the v0.2 API (MatterSim's getState() objects change
/// on the next call), a frozen copy in the v0.1 API (`frozen`).
struct PyState {
  std::shared_ptr<Impl> impl;
  std::size_t agent;
  std::shared_ptr<StateView> frozen;
  std::shared_ptr<StateView> v() const { return frozen ? frozen : impl->view(agent); }
};

class Simulator {
 public:
  Simulator() : impl_(std::make_shared<Impl>()) {}
  // The proxies hold the Impl; dropping them here breaks the cycle (proxies the caller still
  // holds keep the Impl alive).
  ~Simulator() { impl_->proxies.clear(); }
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Pre-init setters: ignored once initialize() has run (MatterSim).
  void setDatasetPath(const std::string& p) {
    if (!impl_->initialized) impl_->dataset_path = p;
  }
  void setNavGraphPath(const std::string& p) {
    if (!impl_->initialized) impl_->nav_graph_path = p;
  }
  void setRenderingEnabled(bool b) {
    if (!impl_->initialized) impl_->rendering = b;
  }
  void setDiscretizedViewingAngles(bool b) {
    if (!impl_->initialized) impl_->config.discretized_views = b;
  }
  void setRestrictedNavigation(bool b) {
    if (!impl_->initialized) impl_->config.restricted_navigation = b;
  }
  void setPreloadingEnabled(bool b) {
    if (!impl_->initialized) impl_->preload = b;
  }
  void setDepthEnabled(bool b) {
    if (!impl_->initialized) impl_->depth = b;
  }
  void setBatchSize(unsigned n) {
    if (impl_->initialized) return;
    if (n < 1) throw InputError("setBatchSize", "size", "must be >= 1, got 0");
    impl_->config.batch_size = static_cast<int>(n);
  }
  void setCacheSize(unsigned n) {
    if (!impl_->initialized) impl_->cache_size = static_cast<int>(n);
  }
  void setSeed(int s) {
    if (!impl_->initialized) impl_->config.seed = s;
  }
  // Not guarded.
  void setCameraResolution(int w, int h) {
    if (impl_->sim) {
      impl_->sim->setCameraResolution(w, h);
    } else if (w <= 0 || h <= 0) {
      throw InputError("setCameraResolution", "", "width and height must be > 0");
    }
    impl_->config.camera_width_px = w;
    impl_->config.camera_height_px = h;
  }
  void setCameraVFOV(double v) {
    if (!std::isfinite(v) || v <= 0.0)
      throw InputError("setCameraVFOV", "vfov", "must be a finite number of radians > 0");
    if (impl_->sim) impl_->sim->setCameraVFOV(v);
    impl_->config.vfov_rad = v;
  }
  bool setElevationLimits(double lo, double hi) {
    if (impl_->sim) impl_->sim->setElevationLimits(lo, hi);
    return impl_->config.setElevationLimits(lo, hi);
  }

  /// navbridge's extra setter: "teleport" (MatterSim), "kinematic" or "physics" on `robot`.
  void setEmbodiment(const std::string& mode, const std::string& robot, const py::object& noise,
                     int max_actions, bool new_episode_moves) {
    EmbodimentOptions o;
    o.mode = mode;
    o.robot_yaml = robot;
    o.max_actions = max_actions;
    if (!noise.is_none()) o.noise_yaml = py::str(noise).cast<std::string>();
    // Plain teleport needs no check of the body library's (nor the library).
    if (mode != "teleport" || !o.noise_yaml.empty() || max_actions < 1) {
      embodimentLibrary().check(o);
    }
    impl_->body_options = o;
    impl_->new_episode_moves = new_episode_moves;
    impl_->episode_started = false;
    if (impl_->initialized) load();
  }
  std::string embodiment() const { return impl_->body_options.mode; }

  void initialize() {
    if (impl_->initialized) return;
    load();
    impl_->initialized = true;
  }

  /// v0.1's initialisation: one agent, getState() returns one state.
  void init() {
    if (impl_->initialized) return;
    if (impl_->config.batch_size != 1)
      throw InputError("init", "",
                       "the v0.1 API (init(), scalar newEpisode/makeAction) has one agent; "
                       "setBatchSize(" +
                           std::to_string(impl_->config.batch_size) +
                           ") belongs to the v0.2 API (call initialize())");
    impl_->v01 = true;
    initialize();
  }

  /// v0.1: newEpisode(scanId, viewpointId="", heading=0, elevation=0); an empty viewpoint is a
  /// random one, drawn as MatterSim v0.1 draws it (the heading and elevation are kept).
  void newEpisodeV01(const std::string& scan, const std::string& vp, double heading,
                     double elevation, bool reset) {
    if (!impl_->initialized) init();
    requireOneAgent("newEpisode");
    const std::string start = vp.empty() ? impl_->sim->drawRandomViewpoint(scan) : vp;
    newEpisode({scan}, {start}, {heading}, {elevation}, reset);
  }

  /// v0.1: makeAction(index, heading, elevation) with scalars.
  void makeActionV01(int index, double heading, double elevation) {
    requireOneAgent("makeAction");
    makeAction({index}, {heading}, {elevation});
  }

  /// `reset`: embodied, start every agent's body afresh even where newEpisode would be a move.
  void newEpisode(const std::vector<std::string>& scans, const std::vector<std::string>& vps,
                  const std::vector<double>& headings, const std::vector<double>& elevations,
                  bool reset) {
    initialize();
    Impl& im = *impl_;
    if (!im.embodied()) {
      im.sim->newEpisode(scans, vps, headings, elevations);
      im.episode_started = true;
      startObservation();
      return;
    }
    // Validate exactly as GraphSim does (same messages), then start (or move) one body per agent.
    GraphSim check(im.graphs(), im.config);
    check.newEpisode(scans, vps, headings, elevations);
    startEmbodied(check, reset ? std::vector<bool>(im.batch(), false) : movesOf(check));
    startObservation();
  }

  void newRandomEpisode(const std::vector<std::string>& scans) {
    initialize();
    Impl& im = *impl_;
    im.sim->newRandomEpisode(scans);
    im.episode_started = true;
    if (im.embodied()) startEmbodied(*im.sim, std::vector<bool>(im.batch(), false));
    startObservation();
  }

  void makeAction(const std::vector<int>& indices, const std::vector<double>& dh,
                  const std::vector<double>& de) {
    Impl& im = *impl_;
    if (!im.initialized)
      throw std::runtime_error("makeAction: call initialize() (or newEpisode) first");
    if (!im.episode_started) throw std::runtime_error("makeAction: call newEpisode first");
    if (!im.embodied()) {
      im.sim->makeAction(indices, dh, de);  // validates before it changes anything
      im.prepareMoves(indices, /*zero_now=*/true);
      im.changed();
      return;
    }
    makeEmbodiedAction(indices, dh, de);
  }

  /// v0.2: the batch's live states; v0.1: one frozen state.
  py::object getState() {
    Impl& im = *impl_;
    if (!im.initialized)
      throw std::runtime_error("getState: call initialize() (or newEpisode) first");
    if (im.v01) return py::cast(PyState{impl_, 0, im.view(0, /*fresh=*/true)});
    py::list out(im.proxies.size());
    for (std::size_t i = 0; i < im.proxies.size(); ++i) out[i] = im.proxies[i];
    return std::move(out);
  }

  /// Releases the renderers (MatterSim's close releases its GL context); the next image makes
  /// them again.
  void close() { impl_->scene_images.reset(); }
  void resetTimers() { impl_->images_rendered = 0; }
  std::string timingInfo() const {
    return "navbridge MatterSim: rendered " + std::to_string(impl_->images_rendered) +
           " images (each on the first access of a state's rgb or depth); no timers";
  }

  const std::shared_ptr<Impl>& impl() const { return impl_; }

 private:
  void requireOneAgent(const char* method) const {
    if (impl_->config.batch_size != 1)
      throw InputError(method, "",
                       "scalar arguments are the v0.1 API, which has one agent; this simulator "
                       "has a batch of " +
                           std::to_string(impl_->config.batch_size) + " (pass lists)");
  }

  /// A new episode: no ViewPoint carries over.
  void startObservation() {
    Impl& im = *impl_;
    for (auto& m : im.moved_to) m = py::object();
    im.changed();
  }

  // A connectivity folder's graphs, shared by the process like MatterSim's NavGraph singleton.
  static std::shared_ptr<const NavGraphSet> sharedGraphs(const std::string& path) {
    static std::mutex mutex;
    static std::map<std::string, std::weak_ptr<const NavGraphSet>> cache;
    std::lock_guard<std::mutex> lock(mutex);
    if (auto hit = cache[path].lock()) return hit;
    auto graphs = std::make_shared<const NavGraphSet>(NavGraphSet::load(path));
    cache[path] = graphs;
    return graphs;
  }

  void load() {
    Impl& im = *impl_;
    im.sim.reset();
    im.body.reset();
    im.teleport_graphs.reset();
    namespace fs = std::filesystem;
    if (!im.embodied() && worldDirsOf(im.nav_graph_path).empty() &&
        fs::exists(fs::path(im.nav_graph_path) / "scans.txt")) {
      im.teleport_graphs = sharedGraphs(im.nav_graph_path);
    } else {
      // World folders (and their world.yaml), bodies, or a path that is neither: the library
      // reads them (and names what is wrong).
      EmbodimentOptions o = im.body_options;
      o.nav_graph_path = im.nav_graph_path;
      o.dataset_path = im.dataset_path;
      o.batch = im.batch();
      im.body = embodimentLibrary().make(o);
    }
    im.sim = std::make_unique<GraphSim>(im.graphs(), im.config);
    im.emb_states.assign(im.batch(), SimState{});
    im.extras.assign(im.batch(), EmbodiedExtras{});
    im.proxies.clear();
    for (std::size_t a = 0; a < im.batch(); ++a)
      im.proxies.push_back(py::cast(PyState{impl_, a, nullptr}));
    im.views.assign(im.batch(), nullptr);
    im.moved_to.assign(im.batch(), py::object());
    im.shots.assign(im.batch(), nullptr);
    im.changed();
  }

  void refreshEmbodied(std::size_t a) {
    Impl& im = *impl_;
    const BodyState b = im.body->state(a);
    SimState& st = im.emb_states[a];
    const NavGraph& g = im.graphs().scan(st.scanId);
    EmbodiedExtras& ex = im.extras[a];
    const int ix = *g.find(b.node_id.empty() ? st.location.viewpointId() : b.node_id);
    const Eigen::Vector3f& p = g.positionF(ix);
    st.location = ViewPoint{&g.viewpointId(ix), ix, p.x(), p.y(), p.z(), 0.0, 0.0, 0.0};
    for (int i = 0; i < 4; ++i) ex.pose[i] = b.pose[i];
    ex.camera_height_m = b.camera_height_m;
    ex.ended = b.ended;
    // The node's candidates, filtered and ordered as MatterSim does at the node (what agents
    // index), measured from the body's horizontal position at the node's camera height
    // (bridge::candidateOrigin, with MatterSim's float32 position): on the node, teleport's.
    std::vector<double> keys;
    bridge::populateNavigable(im.config, g, p, st, keys, &ex.candidate_of);
    const Eigen::Vector3f origin(static_cast<float>(b.pose[0]), static_cast<float>(b.pose[1]),
                                 p.z());
    if (origin != p) bridge::remeasureNavigable(g, origin, st);
  }

  /// Which agents' newEpisode is a move (new_episode_moves): a running body, not ended, on the
  /// same scan, whose localised node reaches the new viewpoint in the graph.
  std::vector<bool> movesOf(const GraphSim& to) const {
    const Impl& im = *impl_;
    std::vector<bool> moves(im.batch(), false);
    if (!im.new_episode_moves || !im.episode_started) return moves;
    for (std::size_t a = 0; a < im.batch(); ++a) {
      const SimState& st = im.emb_states[a];
      const SimState& dst = to.getState()[a];
      if (st.scanId != dst.scanId || im.extras[a].ended) continue;
      const NavGraph& g = im.graphs().scan(st.scanId);
      moves[a] = std::isfinite(g.distance(st.location.ix, dst.location.ix));
    }
    return moves;
  }

  /// Drives agent a's body along the graph's shortest path from its localised node to `to`'s
  /// location, edge by edge as makeAction moves (each a step, its outcome in actionOutcome),
  /// re-planned from wherever the body is localised after each move; stops at the target, at a
  /// move whose outcome is not "reached" (the caller sees why) or when the body's episode ends.
  /// Then the camera takes `to`'s heading and elevation.
  void moveEmbodied(std::size_t a, const SimState& to) {
    Impl& im = *impl_;
    SimState& st = im.emb_states[a];
    EmbodiedExtras& ex = im.extras[a];
    const NavGraph& g = im.graphs().scan(st.scanId);
    const int target = to.location.ix;
    // Re-planning after a move localised off the path may lengthen the way; this bounds it.
    const std::size_t limit = 2 * g.shortestPath(st.location.ix, target).size() + 2;
    for (std::size_t moves = 0; moves < limit && st.location.ix != target && !ex.ended; ++moves) {
      const std::vector<int> path = g.shortestPath(st.location.ix, target);
      if (path.size() < 2) break;
      const bridge::IndexRange nbrs = g.neighbours(path[0]);
      const auto k = static_cast<int>(std::find(nbrs.begin(), nbrs.end(), path[1]) - nbrs.begin());
      {
        py::gil_scoped_release release;
        im.body->step(a, k);
      }
      st.step += 1;
      const BodyState b = im.body->state(a);
      if (b.acted) {
        ex.outcome = b.outcome;
        ex.reason = b.reason;
        ex.off_graph = b.off_graph;
      }
      refreshEmbodied(a);
      if (!b.acted || b.outcome != "reached") break;
    }
    st.heading = to.heading;
    st.elevation = to.elevation;
    st.viewIndex = to.viewIndex;
    refreshEmbodied(a);
  }

  /// Starts each agent's body at `from`'s state, or (moves[a]) drives it there.
  void startEmbodied(const GraphSim& from, const std::vector<bool>& moves) {
    Impl& im = *impl_;
    {
      // Every new body's scan is loaded (or named as missing) before any body changes.
      py::gil_scoped_release release;
      for (std::size_t a = 0; a < im.batch(); ++a) {
        if (!moves[a]) im.body->prepare(from.getState()[a].scanId);
      }
    }
    for (std::size_t a = 0; a < im.batch(); ++a) {
      const SimState& src = from.getState()[a];
      if (moves[a]) {
        moveEmbodied(a, src);
        continue;
      }
      {
        py::gil_scoped_release release;
        im.body->reset(a, src.scanId, src.location.viewpointId(), src.heading,
                       static_cast<std::uint64_t>(im.config.seed));
      }
      SimState& st = im.emb_states[a];
      st.scanId = src.scanId;
      st.step = 0;
      st.heading = src.heading;
      st.elevation = src.elevation;
      st.viewIndex = src.viewIndex;
      st.location = src.location;
      im.extras[a] = EmbodiedExtras{};
      refreshEmbodied(a);
    }
    im.episode_started = true;
  }

  void makeEmbodiedAction(const std::vector<int>& indices, const std::vector<double>& dh,
                          const std::vector<double>& de) {
    Impl& im = *impl_;
    const std::size_t n = im.batch();
    auto size_check = [&](const char* arg, std::size_t size) {
      if (size != n)
        throw InputError("makeAction", arg,
                         "expected " + std::to_string(n) +
                             " entries (one per agent, the batch size), got " +
                             std::to_string(size));
    };
    size_check("indices", indices.size());
    size_check("headingDeltas", dh.size());
    size_check("elevationDeltas", de.size());
    for (std::size_t a = 0; a < n; ++a) {
      const std::size_t count = im.emb_states[a].navigableLocations.size();
      if (indices[a] < 0 || static_cast<std::size_t>(indices[a]) >= count)
        throw InputError("makeAction", "indices[" + std::to_string(a) + "]",
                         "Invalid action index: " + std::to_string(indices[a]) +
                             " in environment " + std::to_string(a) + " of " + std::to_string(n) +
                             "; it has " + std::to_string(count) +
                             " navigable locations (0 = stay)");
      if (!std::isfinite(dh[a]) || !std::isfinite(de[a]))
        throw InputError("makeAction", "headingDeltas/elevationDeltas[" + std::to_string(a) + "]",
                         "expected a finite angle in radians");
    }
    im.prepareMoves(indices, /*zero_now=*/false);
    im.changed();
    for (std::size_t a = 0; a < n; ++a) {
      SimState& st = im.emb_states[a];
      EmbodiedExtras& ex = im.extras[a];
      st.step += 1;
      if (indices[a] > 0) {
        const int k = ex.candidate_of[static_cast<std::size_t>(indices[a])];
        if (ex.ended) {
          ex.outcome = "episode-ended";
          ex.reason = im.body->state(a).end;
        } else {
          {
            py::gil_scoped_release release;
            im.body->step(a, k);
          }
          const BodyState b = im.body->state(a);
          if (b.acted) {
            ex.outcome = b.outcome;
            ex.reason = b.reason;
            ex.off_graph = b.off_graph;
          }
        }
      }
      double h = dh[a], e = de[a];
      if (im.config.discretized_views) {
        h = h > 0 ? kHeadingIncrement : (h < 0 ? -kHeadingIncrement : 0.0);
        e = e > 0 ? kElevationIncrement : (e < 0 ? -kElevationIncrement : 0.0);
      }
      bridge::setViewAngles(im.config, st, st.heading + h, st.elevation + e);
      refreshEmbodied(a);
    }
  }

  std::shared_ptr<Impl> impl_;
};

}  // namespace
}  // namespace navbridge::python

PYBIND11_MODULE(MatterSim, m) {
  namespace py = pybind11;
  using namespace navbridge::python;
  m.doc() =
      "navbridge's MatterSim: the batched MatterSim API over the navigation graph (teleport, "
      "exact MatterSim semantics), and on a robot body with setEmbodiment(). See docs/python.md.";
  registerExceptions(m);

  py::class_<PyViewPoint>(m, "ViewPoint")
      .def_readonly("viewpointId", &PyViewPoint::viewpointId)
      .def_readonly("ix", &PyViewPoint::ix)
      .def_readonly("x", &PyViewPoint::x)
      .def_readonly("y", &PyViewPoint::y)
      .def_readonly("z", &PyViewPoint::z)
      // v0.1's position: a list [x, y, z].
      .def_property_readonly("point",
                             [](const PyViewPoint& v) {
                               py::list p;
                               p.append(v.x);
                               p.append(v.y);
                               p.append(v.z);
                               return p;
                             })
      .def_readonly("rel_heading", &PyViewPoint::rel_heading)
      .def_readonly("rel_elevation", &PyViewPoint::rel_elevation)
      .def_readonly("rel_distance", &PyViewPoint::rel_distance)
      .def("__repr__", [](const PyViewPoint& v) {
        return "<ViewPoint " + v.viewpointId + " ix=" + std::to_string(v.ix) + ">";
      });

  py::class_<PyMat>(m, "Mat", py::buffer_protocol())
      .def_buffer([](const PyMat& mat) {
        const py::ssize_t item = mat.depth ? 2 : 1;
        return py::buffer_info(
            mat.data(), item,
            mat.depth ? py::format_descriptor<std::uint16_t>::format()
                      : py::format_descriptor<std::uint8_t>::format(),
            3, {py::ssize_t{mat.rows()}, py::ssize_t{mat.cols()}, py::ssize_t{mat.channels()}},
            {item * mat.channels() * mat.cols(), item * mat.channels(), item});
      })
      .def_property_readonly(
          "shape",
          [](const PyMat& mat) { return py::make_tuple(mat.rows(), mat.cols(), mat.channels()); })
      .def("__repr__", [](const PyMat& mat) {
        return "<Mat " + std::to_string(mat.rows()) + "x" + std::to_string(mat.cols()) + "x" +
               std::to_string(mat.channels()) +
               (mat.depth ? " uint16 depth (0.25 mm)>" : " uint8 BGR>");
      });

  py::class_<PyState>(m, "SimState")
      .def_property_readonly("scanId", [](const PyState& p) { return p.v()->scanId; })
      .def_property_readonly("step", [](const PyState& p) { return p.v()->step; })
      .def_property_readonly("location",
                             [](const PyState& p) { return py::object(p.v()->navigable[0]); })
      .def_property_readonly("heading", [](const PyState& p) { return p.v()->heading; })
      .def_property_readonly("elevation", [](const PyState& p) { return p.v()->elevation; })
      .def_property_readonly("viewIndex", [](const PyState& p) { return p.v()->viewIndex; })
      // A new list on every access (as pybind11 converts MatterSim's vector), of the same
      // ViewPoint objects for one observation.
      .def_property_readonly(
          "navigableLocations",
          [](const PyState& p) {
            const py::list& nav = p.v()->navigable;
            return py::reinterpret_steal<py::list>(PyList_GetSlice(nav.ptr(), 0, PY_SSIZE_T_MAX));
          })
      // MatterSim's images, rendered at the state's camera on first access (docs/python.md).
      .def_property_readonly(
          "rgb", [](const PyState& p) { return p.impl->image(p.v()->images.get(), false); })
      .def_property_readonly(
          "depth", [](const PyState& p) { return p.impl->image(p.v()->images.get(), true); })
      // navbridge extras (both modes): the body's true pose and the last move's outcome.
      .def_property_readonly("embodiment",
                             [](const PyState& p) { return p.impl->body_options.mode; })
      .def_property_readonly("pose",
                             [](const PyState& p) {
                               const auto v = p.v();
                               if (p.impl->embodied()) {
                                 const double* pose = v->extras.pose;
                                 return py::make_tuple(pose[0], pose[1], pose[2], pose[3]);
                               }
                               // Teleport: the location's floor point and the camera heading.
                               const auto& loc = v->navigable[0].cast<const PyViewPoint&>();
                               const auto* g = p.impl->graphs().find(v->scanId);
                               const double h = g ? g->record(loc.ix).height : 0.0;
                               return py::make_tuple(loc.x, loc.y, loc.z - h, v->heading);
                             })
      .def_property_readonly("actionOutcome",
                             [](const PyState& p) { return p.v()->extras.outcome; })
      .def_property_readonly("actionReason", [](const PyState& p) { return p.v()->extras.reason; })
      .def_property_readonly("offGraph", [](const PyState& p) { return p.v()->extras.off_graph; })
      .def_property_readonly("episodeEnded", [](const PyState& p) { return p.v()->extras.ended; });

  py::class_<Simulator>(m, "Simulator")
      .def(py::init<>())
      .def("setDatasetPath", &Simulator::setDatasetPath)
      .def("setNavGraphPath", &Simulator::setNavGraphPath)
      .def("setRenderingEnabled", &Simulator::setRenderingEnabled)
      .def("setCameraResolution", &Simulator::setCameraResolution)
      .def("setCameraVFOV", &Simulator::setCameraVFOV)
      .def("setElevationLimits", &Simulator::setElevationLimits)
      .def("setDiscretizedViewingAngles", &Simulator::setDiscretizedViewingAngles)
      .def("setRestrictedNavigation", &Simulator::setRestrictedNavigation)
      .def("setPreloadingEnabled", &Simulator::setPreloadingEnabled)
      .def("setDepthEnabled", &Simulator::setDepthEnabled)
      .def("setBatchSize", &Simulator::setBatchSize)
      .def("setCacheSize", &Simulator::setCacheSize)
      .def("setSeed", &Simulator::setSeed)
      .def("setEmbodiment", &Simulator::setEmbodiment, py::arg("mode"), py::arg("robot") = "",
           py::arg("noise") = py::none(), py::arg("max_actions") = 1000,
           py::arg("new_episode_moves") = true,
           "navbridge: 'teleport' (MatterSim), or 'kinematic' / 'physics' on the robot YAML; "
           "new_episode_moves: a newEpisode on the running scan to a node the body reaches "
           "drives it there (newEpisode(..., reset=True) starts afresh)")
      .def("embodiment", &Simulator::embodiment)
      .def("initialize", &Simulator::initialize)
      .def("init", &Simulator::init, "the v0.1 API's initialize(): one agent, scalar calls")
      .def("newEpisode", &Simulator::newEpisode, py::arg("scanIds"), py::arg("viewpointIds"),
           py::arg("headings"), py::arg("elevations"), py::kw_only(), py::arg("reset") = false)
      .def("newEpisode", &Simulator::newEpisodeV01, py::arg("scanId"), py::arg("viewpointId") = "",
           py::arg("heading") = 0.0, py::arg("elevation") = 0.0, py::kw_only(),
           py::arg("reset") = false)
      .def("newRandomEpisode", &Simulator::newRandomEpisode)
      .def("makeAction", &Simulator::makeAction)
      .def("makeAction", &Simulator::makeActionV01)
      .def("getState", &Simulator::getState)
      .def("close", &Simulator::close)
      .def("resetTimers", &Simulator::resetTimers)
      .def("timingInfo", &Simulator::timingInfo);
}
