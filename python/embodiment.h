#pragma once

// The embodied half of the MatterSim module: a batch of robot bodies, one per agent, each
// stepped through bridge::EmbodiedSession. It lives in its own library,
// libnavbridge_python_embodiment.so, which the MatterSim module loads only when a run asks for
// a body (setEmbodiment kinematic or physics) or for navbridge world folders; a teleport run on
// a Matterport3D connectivity folder loads nothing but the graph library (docs/python.md).
//
// This header uses graph-level types only, so the module builds without the simulator's.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bridge/graph/nav_graph.h"

namespace navbridge::python {

/// What setEmbodiment() and the simulator's paths ask for.
struct EmbodimentOptions {
  std::string mode = "teleport";  ///< "teleport", "kinematic" or "physics".
  std::string robot_yaml;         ///< robot spec; required unless teleport.
  std::string noise_yaml;         ///< noise profile (configs/noise/), or empty for none.
  int max_actions = 0;            ///< actions per episode, >= 1.
  std::string nav_graph_path;     ///< world folder(s) or a connectivity folder.
  std::string dataset_path;       ///< scene meshes for a connectivity folder.
  std::size_t batch = 1;          ///< agents.
};

/// One agent's body after its last reset or step.
struct BodyState {
  /// The node the body is localised on (at the end: its last); empty when the episode failed
  /// before it had one.
  std::string node_id;
  double pose[4] = {0, 0, 0, 0};  ///< true floor point x, y, z (m, world frame) and heading (rad).
  double camera_height_m = 0.0;   ///< camera above the floor point.
  bool ended = false;             ///< the body's episode ended (max actions, fell, error).
  std::string end;                ///< why it ended ("stop", "max-actions", "fell", "error").
  bool acted = false;             ///< an action has been executed since the reset.
  std::string outcome;            ///< the last action's outcome and reason, when acted.
  std::string reason;
  bool off_graph = false;
};

/// A batch of bodies on shared, read-only worlds.
class Embodiment {
 public:
  virtual ~Embodiment() = default;
  /// The navigation graphs of the worlds (for the teleport simulator too).
  virtual const bridge::NavGraphSet& graphs() const = 0;
  /// Loads what a body on `scan` needs (a connectivity folder's meshes are read per scan, on the
  /// first episode there); throws InputError naming a missing mesh.
  virtual void prepare(const std::string& scan) = 0;
  /// Starts `agent`'s body at `viewpoint` of `scan`, facing `heading_rad`. Its draws are seeded
  /// from `run_seed` and the agent's episode id "agent<index>" (bridge::episodeSeed).
  virtual void reset(std::size_t agent, const std::string& scan, const std::string& viewpoint,
                     double heading_rad, std::uint64_t run_seed) = 0;
  /// Moves `agent`'s body to the localised node's neighbour `candidate` (graph order).
  virtual void step(std::size_t agent, int candidate) = 0;
  virtual BodyState state(std::size_t agent) const = 0;
};

/// One camera image MatterSim's state shows (state.rgb, state.depth).
struct CameraRequest {
  std::string scan;
  double p_W_floor[3] = {0, 0, 0};  ///< the floor point below the camera, m, world frame.
  double camera_height_m = 0.0;     ///< the optical centre is this far above p_W_floor.
  double heading_rad = 0.0;         ///< camera heading (sim/core/angles.h convention).
  double elevation_rad = 0.0;       ///< camera elevation, positive up.
  int width = 0, height = 0;        ///< pixels.
  double vfov_rad = 0.0;            ///< vertical field of view.
  bool depth = false;               ///< also render depth.
};

/// A rendered camera image, row-major, top row first.
struct CameraImages {
  int width = 0, height = 0;
  std::vector<std::uint8_t> bgr;  ///< width * height * 3, B, G, R (MatterSim's cv::Mat).
  /// width * height, z-depth in 0.25 mm (value / 4000 = metres, MatterSim's unit), 0 = none.
  std::vector<std::uint16_t> depth;
};

/// Renders the scenes of one navGraphPath (world folders' meshes, or a connectivity folder's
/// `<dataset>/<scan>/<scan>.glb`), with sim::Renderer exactly as `navbridge render` does at the
/// same camera. Scenes are loaded on the first image of a scan. Not thread-safe (one per
/// Simulator, used with the GIL held).
class SceneImages {
 public:
  virtual ~SceneImages() = default;
  /// Renders `request`; InputError naming the scan and the files looked for when the scan has
  /// no mesh.
  virtual void render(const CameraRequest& request, CameraImages& out) = 0;
};

/// The library's entry points (navbridge_python_embodiment()).
struct EmbodimentLibrary {
  /// Checks mode, robot, noise and max_actions as setEmbodiment() must (InputError).
  void (*check)(const EmbodimentOptions& options);
  /// Loads the worlds (shared by the process, like MatterSim's NavGraph singleton) and makes
  /// the batch; InputError for bad paths or files.
  std::unique_ptr<Embodiment> (*make)(const EmbodimentOptions& options);
  /// The renderer of the scenes of options.nav_graph_path / options.dataset_path (only those two
  /// fields are read); InputError for a path that is no world or connectivity folder.
  std::unique_ptr<SceneImages> (*makeImages)(const EmbodimentOptions& options);
};

/// Loads libnavbridge_python_embodiment.so from the folder of libnavbridge_graph.so on first
/// use; InputError naming setEmbodiment when it cannot be loaded.
const EmbodimentLibrary& embodimentLibrary();

}  // namespace navbridge::python
