// libnavbridge_python_embodiment.so: the MatterSim module's bodies (python/embodiment.h).

#include "python/embodiment.h"

#include <map>
#include <vector>

#include "bridge/episode/session.h"
#include "python/scene_images.h"
#include "python/world_dirs.h"
#include "python/worlds.h"
#include "sim/core/error.h"

namespace navbridge::python {
namespace {

class SessionBatch : public Embodiment {
 public:
  explicit SessionBatch(const EmbodimentOptions& o) : options_(o) {
    mode_ = bridge::parseBridgeMode(o.mode, "setEmbodiment: mode");
    // A connectivity folder's meshes are loaded per scan when a body first needs one (clients
    // list scans they never run on, e.g. MP3D's ZMojNkEp431 for angle features); world folders
    // bring theirs.
    per_scan_ = worldDirsOf(o.nav_graph_path).empty();
    worlds_ = sharedWorlds(o.nav_graph_path, o.dataset_path, o.robot_yaml,
                           !per_scan_ && mode_ != bridge::BridgeMode::kTeleport,
                           mode_ == bridge::BridgeMode::kPhysics);
    config_.mode = mode_;
    config_.max_actions = o.max_actions;
    if (!o.noise_yaml.empty()) config_.noise = bridge::loadNoiseConfig(o.noise_yaml);
    sessions_.resize(o.batch);
  }

  const bridge::NavGraphSet& graphs() const override { return worlds_->graphs(); }

  void prepare(const std::string& scan) override { (void)worldOf(scan); }

  void reset(std::size_t agent, const std::string& scan, const std::string& viewpoint,
             double heading_rad, std::uint64_t run_seed) override {
    const bridge::EmbodiedWorld& w = worldOf(scan);
    auto& session = sessions_.at(agent);
    if (!session || &session->world() != &w) {
      session = std::make_unique<bridge::EmbodiedSession>(w, config_);
    }
    bridge::Episode e;
    e.instr_id = "agent" + std::to_string(agent);
    e.scan = scan;
    e.path = {viewpoint};
    e.heading_rad = heading_rad;
    session->reset(e, bridge::episodeSeed(run_seed, e.instr_id));
  }

  void step(std::size_t agent, int candidate) override {
    sessions_.at(agent)->step(agent::Action::MoveTo(candidate));
  }

  BodyState state(std::size_t agent) const override {
    const bridge::EmbodiedSession& s = *sessions_.at(agent);
    BodyState out;
    if (!s.done()) {
      out.node_id = s.observation().viewpoint_id;
    } else if (!s.record().discrete_path.empty()) {
      out.node_id = s.record().discrete_path.back();
    }
    const bridge::PoseSample pose = s.pose();
    out.pose[0] = pose.p_W.x();
    out.pose[1] = pose.p_W.y();
    out.pose[2] = pose.p_W.z();
    out.pose[3] = pose.heading_rad;
    out.camera_height_m = s.world().body.camera_height_m;
    out.ended = s.done();
    out.end = episodeEndName(s.record().end);
    if (const bridge::ActionRecord* r = s.lastAction()) {
      out.acted = true;
      out.outcome = actionOutcomeName(r->outcome);
      out.reason = r->reason;
      out.off_graph = r->off_graph;
    }
    return out;
  }

 private:
  const bridge::EmbodiedWorld& worldOf(const std::string& scan) {
    if (mode_ == bridge::BridgeMode::kTeleport) return worlds_->world(scan);
    if (!per_scan_) {
      const bridge::EmbodiedWorld& w = worlds_->world(scan);
      if (w.collision == nullptr) {
        throw InputError(options_.nav_graph_path, "",
                         worldFolderMissing(options_.nav_graph_path, scan));
      }
      return w;
    }
    auto& w = scene_worlds_[scan];
    if (!w) {
      // A scan without a mesh is fine until a body needs it; then the error names the scan and
      // every file looked for.
      if (worlds_->graphs().find(scan) != nullptr) (void)scanMeshPath(options_.dataset_path, scan);
      w = sharedWorlds(options_.nav_graph_path, options_.dataset_path, options_.robot_yaml, true,
                       mode_ == bridge::BridgeMode::kPhysics, scan);
    }
    return w->world(scan);
  }

  EmbodimentOptions options_;
  bridge::BridgeMode mode_ = bridge::BridgeMode::kTeleport;
  bool per_scan_ = false;
  std::shared_ptr<const bridge::EvalWorlds> worlds_;  // graphs (and world folders' meshes)
  std::map<std::string, std::shared_ptr<const bridge::EvalWorlds>> scene_worlds_;
  bridge::BridgeConfig config_;
  std::vector<std::unique_ptr<bridge::EmbodiedSession>> sessions_;
};

void check(const EmbodimentOptions& o) {
  const bridge::BridgeMode m = bridge::parseBridgeMode(o.mode, "setEmbodiment: mode");
  if (m != bridge::BridgeMode::kTeleport && o.robot_yaml.empty())
    throw InputError("setEmbodiment", "robot", "required in " + o.mode + " mode");
  if (o.max_actions < 1) throw InputError("setEmbodiment", "max_actions", "must be >= 1");
  if (!o.noise_yaml.empty()) {
    // A noise profile (configs/noise/*.yaml, docs/robustness.md).
    if (m == bridge::BridgeMode::kTeleport)
      throw InputError("setEmbodiment", "noise", "teleport mode has no body to be noisy");
    (void)bridge::loadNoiseConfig(o.noise_yaml);
  }
}

std::unique_ptr<Embodiment> make(const EmbodimentOptions& o) {
  return std::make_unique<SessionBatch>(o);
}

const EmbodimentLibrary kLibrary{&check, &make, &makeSceneImages};

}  // namespace
}  // namespace navbridge::python

extern "C" __attribute__((visibility("default"))) const navbridge::python::EmbodimentLibrary*
navbridge_python_embodiment() {
  return &navbridge::python::kLibrary;
}
