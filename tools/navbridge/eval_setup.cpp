#include "tools/navbridge/eval_setup.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <thread>

#include "bridge/run/agent_factory.h"
#include "sim/core/error.h"
#include "tools/navbridge/mpi_session.h"

namespace navbridge::tools {

namespace fs = std::filesystem;

void addEvalSetupOptions(CLI::App& app, EvalSetupOptions& o, bool curves) {
  addWorldSourceOptions(app, o);
  app.add_option("--episodes", o.episodes,
                 "Episode files (R2R / RxR JSON or JSON Lines; VLN-CE .json.gz, started at the "
                 "node nearest the start, to the node nearest the reference path's end)");
  app.add_option("--episode-set", o.episode_sets,
                 "Episode sets of the worlds by name (e.g. val_seen_r2r), from world.yaml");
  app.add_option("--agent", o.agent, bridge::AgentFactory::kHelp)->default_val("oracle");
  if (curves) {
    app.add_option("--mode", o.modes, "kinematic or physics (repeatable: one curve each)")
        ->required();
    app.add_option("--robot", o.robots, "Robot body (configs/robots/*.yaml; repeatable)")
        ->required();
  } else {
    app.add_option("--mode", o.mode, "teleport, kinematic or physics")->default_val("physics");
    app.add_option("--robot", o.robot,
                   "Robot body (configs/robots/*.yaml); required unless teleport");
  }
  app.add_option("--planner", o.planner, "Planner settings YAML (configs/planner/*.yaml)");
  app.add_option("--controller", o.controller,
                 "Controller settings YAML (configs/controller/*.yaml)");
  app.add_option("--noise", o.noise,
                 "Noise profile (configs/noise/*.yaml): actuation, slip, drift, localisation and "
                 "start-pose noise; kinematic and physics modes (docs/robustness.md)");
  app.add_option("--seed", o.seed, "Run seed (every draw is seeded from it and the episode id)")
      ->default_val(1)
      ->check(seedDigits());
  app.add_option("--max-episodes", o.max_episodes,
                 "Run at most this many episodes (of a shard; default all)")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()));
  app.add_option("--max-actions", o.max_actions, "Agent actions per episode before it is stopped")
      ->default_val(30);
  app.add_option("--max-moves", o.max_moves,
                 "Actions per episode of agents off the graph (lowlevel, waypoint, command action "
                 "spaces; VLN-CE's 500) before they are stopped")
      ->default_val(500);
  app.add_flag("!--no-sliding", o.sliding,
               "Discrete moves of agents off the graph (teleport, kinematic) that hit something "
               "do not happen, instead of sliding along it (VLN-CE's allow_sliding off)");
  app.add_option("--waypoint-max", o.waypoint_max_m,
                 "Waypoint agents' distances are capped at this, m")
      ->default_val(3.0);
  app.add_option("--stuck-window", o.stuck_window,
                 "An episode is stuck when over this many actions the body moved < 0.2 m and "
                 "turned < 15 degrees (VLN-PE)")
      ->default_val(10);
  app.add_option("--threads", o.threads,
                 "Worker threads (0: all cores, divided among the MPI ranks of a machine); "
                 "records do not depend on it")
      ->default_val(0);
  app.add_option("--shard", o.shard,
                 "Run only shard i of K (i/K, e.g. 0/4) of the episodes, chosen by episode id; "
                 "join the shards with `navbridge merge`");
  app.add_flag("--mpi", o.mpi,
               "Run as one rank of `mpirun -np K navbridge ...`: each rank takes its shard, "
               "rank 0 merges into --out");
  app.add_flag("--quiet", o.quiet, "No progress bar");
  if (!curves) {
    // Robustness averages its runs' records, where errored episodes are already failures.
    app.add_flag("--allow-errors", o.allow_errors,
                 "Exit 0 even when episodes ended with an error (they still score as failures; "
                 "without it the run exits 1 after writing everything)");
  }
}

namespace {

// Ranks on this machine, as OpenMPI tells them (1 when not under mpirun).
int localRanks() {
  const char* n = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  const int k = n ? std::atoi(n) : 1;
  return k > 0 ? k : 1;
}

}  // namespace

bridge::EvalSummary runEvalDistributed(const bridge::EvalSetup& setup, bridge::EvalOptions options,
                                       const std::string& out_dir, const MpiSession* mpi) {
  if (!mpi) return bridge::runEvaluation(setup.worlds, setup.episodes, options, out_dir);
  const MpiSession& session = *mpi;
  const int k = session.size();
  const int r = session.rank();
  options.shard = {r, k};
  if (options.threads == 0) {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    options.threads = std::max(1, cores / localRanks());
  }
  if (r != 0) options.progress = false;
  auto rankDir = [&](int i) {
    return (fs::path(out_dir) / "shards" /
            ("rank-" + std::to_string(i) + "-of-" + std::to_string(k)))
        .string();
  };
  if (!options.resume && fs::exists(fs::path(out_dir) / "episodes.jsonl")) {
    throw InputError((fs::path(out_dir) / "episodes.jsonl").string(), "",
                     "exists already: use --resume to continue that run, or another --out");
  }
  bridge::EvalSummary summary;
  try {
    summary = bridge::runEvaluation(setup.worlds, setup.episodes, options, rankDir(r));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "navbridge: rank %d of %d failed: %s\n", r, k, e.what());
    session.abort(dynamic_cast<const InputError*>(&e) ? 2 : 1);
  }
  session.barrier();
  if (r == 0) {
    std::vector<std::string> dirs;
    for (int i = 0; i < k; ++i) dirs.push_back(rankDir(i));
    summary = bridge::mergeRuns(dirs, out_dir);
  }
  session.barrier();
  return summary;
}

}  // namespace navbridge::tools
