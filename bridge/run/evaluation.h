#pragma once

// `navbridge eval`: runs an agent over episodes in worlds, in one bridge mode, and writes
// RUN_DIR/episodes.jsonl (one line per episode, appended and flushed as each ends) and
// RUN_DIR/summary.json. A run can be resumed: finished episodes are kept and skipped, a line
// cut short by a kill is dropped, so a resumed run's file equals an uninterrupted run's.
//
// Episodes run on worker threads (one dynamics world per worker and scan, over the shared
// read-only worlds); records are appended as they finish and, when the run ends, the file is
// rewritten in instruction-id order, so a finished run's files do not depend on the number of
// threads, on sharding (bridge/run/shard.h, merged by mergeRuns) or on restarts.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "agent/graph_view.h"
#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/run/shard.h"
#include "bridge/run/summary.h"

namespace navbridge::agent {
class AgentProcessPool;  // agent/external_agent.h
}

namespace navbridge::bridge {

/// The worlds an evaluation runs in: graphs for every scan, and per scan the collision and
/// physics structures when the mode needs them. Built once, shared read-only.
class EvalWorlds {
 public:
  /// World folders (docs/worlds.md). Meshes are loaded only when `need_scene`.
  static EvalWorlds fromWorldDirs(const std::vector<std::string>& dirs, const sim::BodySpec& body,
                                  bool need_scene, bool need_physics);
  /// Matterport3D-style data: a connectivity folder, and scene meshes at
  /// `<scenes_dir>/<scan>/<scan>.glb` (or .obj/.ply) with the given up axis, loaded only for the
  /// scans in `scans`. Every listed scan's graph is loaded, or with `only_these_graphs` just
  /// those of `scans`.
  static EvalWorlds fromConnectivity(const std::string& connectivity_dir,
                                     const std::string& scenes_dir, const std::string& up_axis,
                                     const std::vector<std::string>& scans,
                                     const sim::BodySpec& body, bool need_scene, bool need_physics,
                                     bool only_these_graphs = false);
  EvalWorlds();
  ~EvalWorlds();
  EvalWorlds(EvalWorlds&&) noexcept;
  EvalWorlds& operator=(EvalWorlds&&) noexcept;

  /// Adds graph-only scans (no mesh) from `<connectivity_dir>/<scan>_connectivity.json`, e.g. a
  /// Matterport3D graph kept beside world folders; their world() has no collision or physics.
  /// Throws InputError naming the file for a scan already loaded.
  void addGraphs(const std::string& connectivity_dir, const std::vector<std::string>& scans,
                 const sim::BodySpec& body);

  const NavGraphSet& graphs() const { return graphs_; }
  /// The embodied world of a scan; throws InputError for an unknown scan.
  const EmbodiedWorld& world(const std::string& scan) const;

 private:
  struct SceneData;
  void addScene(const std::string& scan, sim::Scene scene, const sim::BodySpec& body,
                bool need_physics);
  NavGraphSet graphs_;
  std::map<std::string, std::unique_ptr<SceneData>> scenes_;
  std::map<std::string, std::unique_ptr<EmbodiedWorld>> worlds_;
};

/// Stops a run: thrown by an agent's reset() or act() (the episode it was in is not recorded),
/// and by runEvaluation when it stopped early (EvalOptions::stop, or an agent threw it). The
/// episodes recorded so far stay in RUN_DIR/episodes.jsonl, summary.json is not written; a
/// resume runs the rest.
class RunInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Makes the agent of one episode (the episode's scan graph outlives it). Called by the workers
/// concurrently: it must be thread-safe.
using AgentMaker =
    std::function<std::unique_ptr<agent::Agent>(const Episode&, const agent::GraphView&)>;

struct EvalOptions {
  BridgeConfig bridge;
  /// An AgentFactory spec (bridge/run/agent_factory.h); with make_agent set, only the name the
  /// run is recorded under (run.json, summary.json), e.g. "python:MyAgent".
  std::string agent = "oracle";
  /// When set, makes the agents instead of the `agent` spec (Python's run_eval with a callable).
  AgentMaker make_agent;
  /// When set, polled before each episode: once true the workers start no further episode and,
  /// after the episodes in flight are recorded, runEvaluation throws RunInterrupted (unless
  /// every episode had been recorded). Not owned; must outlive the run.
  const std::atomic<bool>* stop = nullptr;
  std::string action_space = "graph";  ///< the agent's (agent::actionSpaceName).
  /// The processes of an external `agent` (AgentFactory::externalProcesses), whose first hello
  /// gave `action_space` and bridge.image_channels; null: the run makes its own.
  std::shared_ptr<agent::AgentProcessPool> agent_processes;
  std::uint64_t seed = 1;
  bool resume = false;
  int max_episodes = -1;  ///< < 0: all (of this shard).
  int threads = 0;        ///< worker threads; 0: all cores. Records do not depend on it.
  Shard shard;            ///< this process runs only its shard of the episodes.
  bool progress = false;  ///< draw a progress bar on stderr.
  std::string robot_name;
  /// Recorded in summary.json for `navbridge report` (absolute paths; empty: not written).
  std::vector<std::string> worlds;
  std::string robot_file;
  /// What else decides the records, by name (episode files and sets, worlds, planner,
  /// controller and render settings; evalOptions fills it): written to RUN_DIR/run.json with
  /// the fields above, and a resume must repeat it (bridge/run/run_folder.h).
  std::map<std::string, std::string> inputs;
};

/// Runs the evaluation into `out_dir` (created if needed), which it owns for the run's life
/// (RunFolderLock: a second process is refused). Writes RUN_DIR/run.json, the run's settings,
/// before any episode; a resume with other settings is refused. Throws InputError for bad input
/// (found before any episode runs), RunInterrupted when the run stopped early (EvalOptions::stop).
EvalSummary runEvaluation(const EvalWorlds& worlds, const std::vector<Episode>& episodes,
                          const EvalOptions& options, const std::string& out_dir);

/// Merges finished runs of the same settings (shards, job-array parts, MPI ranks) into
/// `out_dir`: the union of their records (an episode in several runs must have the same
/// record), sorted by instruction id, and the summary. Throws InputError naming the run folder
/// for a missing or unfinished run, conflicting records or different settings (summary.json's,
/// and run.json's but the shard where both runs have one). `out_dir` is locked while it is
/// written; `navbridge merge` also requires it new (requireNewOutputFolder).
EvalSummary mergeRuns(const std::vector<std::string>& run_dirs, const std::string& out_dir);

}  // namespace navbridge::bridge
