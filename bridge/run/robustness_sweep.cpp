#include "bridge/run/robustness_sweep.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

#include "sim/core/error.h"
#include "sim/core/progress.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

std::vector<RobustnessRun> robustnessRuns(const std::vector<NoiseSweep>& sweeps, int seeds) {
  std::vector<RobustnessRun> runs;
  for (int k = 1; k <= seeds; ++k) runs.push_back({"none", 0.0, k});
  for (const auto& sw : sweeps)
    for (double l : sw.levels)
      if (l != 0.0)
        for (int k = 1; k <= seeds; ++k) runs.push_back({sw.model, l, k});
  return runs;
}

std::size_t RobustnessPlan::total() const {
  return runs.size() * settings.modes.size() * settings.robots.size();
}

RobustnessPlan planRobustness(const RobustnessSettings& settings) {
  if (settings.seeds < 1) throw InputError("--seeds", "", "must be at least 1");
  if (settings.seeds > 1000) {
    throw InputError("--seeds", "", fmt::format("must be at most 1000, got {}", settings.seeds));
  }
  if (!settings.eval.shard.empty())
    throw InputError("--shard", "", "robustness runs split with --mpi (or --threads)");
  RobustnessPlan plan;
  for (const auto& s : settings.sweeps) {
    plan.sweeps.push_back(parseNoiseSweep(s));
    NoiseConfig probe;
    probe.multiplier(plan.sweeps.back().model, "--sweep");
    // As the profiles' multipliers (bridge/motion/noise.cpp): beyond 100 it is not noise.
    const std::vector<double>& levels = plan.sweeps.back().levels;
    if (levels.size() > 64) {
      throw InputError("--sweep", "",
                       fmt::format("{} has {} levels (0 included), at most 64 are accepted",
                                   plan.sweeps.back().model, levels.size()));
    }
    for (double level : levels) {
      if (level > 100.0) {
        throw InputError("--sweep", "",
                         fmt::format("level {:g} of {} is not a multiplier in [0, 100]", level,
                                     plan.sweeps.back().model));
      }
    }
  }
  for (const auto& m : settings.modes) {
    if (m != "kinematic" && m != "physics")
      throw InputError("--mode", "", "robustness needs a body: kinematic or physics, got " + m);
  }
  plan.base = settings.eval.noise.empty() ? locobotNoise() : loadNoiseConfig(settings.eval.noise);
  plan.settings = settings;
  plan.runs = robustnessRuns(plan.sweeps, settings.seeds);
  return plan;
}

NoiseConfig robustnessNoise(const NoiseConfig& base, const RobustnessRun& run) {
  NoiseConfig noise = base;
  noise.actuation = noise.slip = 0.0;
  noise.drift = noise.localisation = 0.0;
  noise.start = 0.0;
  if (run.level != 0.0) noise.multiplier(run.model, "--sweep") = run.level;
  return noise;
}

std::string robustnessRunDir(const std::string& out, const std::string& mode,
                             const std::string& robot_name, const RobustnessRun& run) {
  const fs::path curve_dir = fs::path(out) / "runs" / (mode + "-" + robot_name);
  return (curve_dir / levelName(run.model, run.level) / ("seed-" + std::to_string(run.seed)))
      .string();
}

RobustnessInfo robustnessInfo(const RobustnessPlan& plan) {
  const RobustnessSettings& s = plan.settings;
  RobustnessInfo info;
  info.agent = s.eval.agent;
  info.worlds = s.eval.worlds;
  info.connectivity = s.eval.connectivity;
  info.episode_sets = s.eval.episode_sets;
  info.episode_files = s.eval.episodes;
  info.max_episodes = s.eval.max_episodes;
  info.max_actions = s.eval.max_actions;
  info.modes = s.modes;
  info.robots = s.robots;
  info.seeds = s.seeds;
  info.noise_profile = s.eval.noise;
  for (const NoiseSweep& sw : plan.sweeps)
    info.sweeps.push_back({sw.model, sw.levels, noiseScales(plan.base, sw.model)});
  info.command = s.command;
  return info;
}

std::vector<RobustnessRow> runRobustness(const RobustnessPlan& plan,
                                         const RobustnessRunner& run_one, bool lead) {
  const RobustnessSettings& s = plan.settings;
  const bool report = lead && !s.eval.quiet;
  // On a terminal, one bar over the runs (the runs' own bars would overwrite it).
  ProgressBar bar(plan.total(), "runs", !report);
  const bool lines = report && !bar.enabled();
  const auto start = std::chrono::steady_clock::now();
  std::size_t total = plan.total();  // less the runs --resume keeps
  std::size_t done = 0;              // runs run
  std::vector<RobustnessRow> rows;
  for (const auto& mode : s.modes) {
    for (const auto& robot : s.robots) {
      EvalSettings eo = s.eval;
      eo.mode = mode;
      eo.robot = robot;
      eo.noise.clear();
      EvalSetup setup = loadEvalSetup(eo);
      setup.options.bridge.rendering = observationRendering(eo, setup.episodes, setup.body);
      setup.options.bridge.lookup = observationLookup(eo, setup.episodes, setup.worlds.graphs());
      const std::string curve = mode + "/" + setup.body.name;
      auto dirOf = [&](const RobustnessRun& r) {
        return robustnessRunDir(s.out, mode, setup.body.name, r);
      };
      auto kept = [&](const RobustnessRun& r) {
        return s.resume && fs::exists(fs::path(dirOf(r)) / "summary.json");
      };
      for (const RobustnessRun& r : plan.runs)
        if (kept(r)) --total;
      bar.setTotal(total);
      // The runs of each (model, level), in seed order.
      std::map<std::pair<std::string, double>, std::vector<std::string>> level_runs;
      for (const RobustnessRun& r : plan.runs) {
        const std::string dir = dirOf(r);
        level_runs[{r.model, r.level}].push_back(dir);
        if (kept(r)) continue;
        EvalOptions options = setup.options;
        options.seed = static_cast<std::uint64_t>(r.seed);
        options.resume = s.resume;
        options.bridge.noise = robustnessNoise(plan.base, r);
        options.progress = false;
        const std::string what =
            fmt::format("{} {} seed {}", curve, levelName(r.model, r.level), r.seed);
        if (lines) {
          const double elapsed =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          std::string eta;
          if (done > 0) {
            eta = fmt::format("  (elapsed {}, ETA {})", durationText(elapsed),
                              durationText(elapsed / static_cast<double>(done) *
                                           static_cast<double>(total - done)));
          }
          std::fprintf(stderr, "[%zu/%zu] %s%s\n", done + 1, total, what.c_str(), eta.c_str());
        }
        bar.setStatus(what);
        bar.update(done);  // shows the run's name
        run_one(setup, std::move(options), dir);
        bar.update(++done);
      }
      if (!lead) continue;
      for (const auto& [key, dirs] : level_runs) {
        RobustnessRow row = aggregateLevel(dirs);
        row.curve = curve;
        row.model = key.first;
        row.level = key.second;
        for (const auto& d : dirs)
          row.runs.push_back(fs::path(d).lexically_relative(fs::path(s.out)).generic_string());
        rows.push_back(std::move(row));
      }
    }
  }
  bar.finish();
  std::vector<std::string> order;
  for (const NoiseSweep& sw : plan.sweeps) order.push_back(sw.model);
  sortRobustnessRows(rows, order);
  return rows;
}

std::string robustnessTableText(const std::vector<RobustnessRow>& rows) {
  std::string out = fmt::format("{:<22} {:<14} {:>6} {:>22} {:>22} {:>22}\n", "curve", "model",
                                "level", "success [95% CI]", "spl", "ndtw");
  for (const auto& r : rows) {
    auto cell = [&](const char* m) {
      const auto& e = r.metrics.at(m);
      return fmt::format("{:.3f} [{:.3f}, {:.3f}]", e.mean, e.lo, e.hi);
    };
    out += fmt::format("{:<22} {:<14} {:>6g} {:>22} {:>22} {:>22}\n", r.curve, r.model, r.level,
                       cell("success"), cell("spl"), cell("ndtw"));
  }
  return out;
}

}  // namespace navbridge::bridge
