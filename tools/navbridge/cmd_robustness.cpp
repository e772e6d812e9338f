#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bridge/motion/noise.h"
#include "bridge/run/robustness.h"
#include "sim/core/error.h"
#include "tools/navbridge/commands.h"
#include "tools/navbridge/eval_setup.h"
#include "tools/navbridge/mpi_session.h"

namespace navbridge::tools {

namespace fs = std::filesystem;

Command addRobustness(CLI::App& app) {
  struct Options : EvalSetupOptions {
    std::vector<std::string> sweeps;
    int seeds = 5;
    std::string out;
    bool resume = false;
  };
  auto o = std::make_shared<Options>();
  addEvalSetupOptions(app, *o, /*curves=*/true);
  app.add_option("--sweep", o->sweeps,
                 std::string("MODEL=L0,L1,... noise multipliers of one model (") +
                     bridge::kNoiseModels + "); repeatable, one model varied at a time")
      ->required();
  app.add_option("--seeds", o->seeds, "Run seeds per level (1..N)")->default_val(5);
  app.add_option("--out", o->out, "Output folder: runs/, robustness.csv, robustness.json, plots/")
      ->required();
  app.add_flag("--resume", o->resume, "Continue in --out: finished runs are kept, others resumed");
  app.footer(
      "Runs `navbridge eval` for every mode x robot x sweep level x seed, with the --noise\n"
      "profile's magnitudes (default: configs/noise/locobot.yaml's built-in values) scaled by\n"
      "the level for the swept model and every other model off; level 0 is the noise-free run,\n"
      "identical to `navbridge eval --seed K`. Writes each metric's mean with a 95% bootstrap\n"
      "interval per level, and plots (docs/robustness.md).");
  return [o] {
    if (o->seeds < 1) throw InputError("--seeds", "", "must be at least 1");
    if (!o->shard.empty())
      throw InputError("--shard", "", "robustness runs split with --mpi (or --threads)");
    std::vector<bridge::NoiseSweep> sweeps;
    for (const auto& s : o->sweeps) {
      sweeps.push_back(bridge::parseNoiseSweep(s));
      bridge::NoiseConfig probe;
      probe.multiplier(sweeps.back().model, "--sweep");
    }
    for (const auto& m : o->modes) {
      if (m != "kinematic" && m != "physics")
        throw InputError("--mode", "", "robustness needs a body: kinematic or physics, got " + m);
    }
    const bridge::NoiseConfig base =
        o->noise.empty() ? bridge::locobotNoise() : bridge::loadNoiseConfig(o->noise);
    std::unique_ptr<MpiSession> mpi;
    if (o->mpi) mpi = std::make_unique<MpiSession>();
    const bool lead = !mpi || mpi->rank() == 0;
    const bool tty = !o->quiet && isatty(2);

    struct Run {
      std::string model;
      double level;
      int seed;
    };
    std::vector<Run> plan;
    for (int k = 1; k <= o->seeds; ++k) plan.push_back({"none", 0.0, k});
    for (const auto& sw : sweeps)
      for (double l : sw.levels)
        if (l != 0.0)
          for (int k = 1; k <= o->seeds; ++k) plan.push_back({sw.model, l, k});
    const std::size_t total = plan.size() * o->modes.size() * o->robots.size();
    std::size_t done = 0;
    std::vector<bridge::RobustnessRow> rows;
    for (const auto& mode : o->modes) {
      for (const auto& robot : o->robots) {
        EvalSetupOptions eo = *o;
        eo.mode = mode;
        eo.robot = robot;
        eo.noise.clear();
        bridge::EvalSetup setup = bridge::loadEvalSetup(eo);
        setup.options.bridge.rendering =
            bridge::observationRendering(eo, setup.episodes, setup.body);
        const std::string curve = mode + "/" + setup.body.name;
        const fs::path curve_dir = fs::path(o->out) / "runs" / (mode + "-" + setup.body.name);
        std::map<std::string, std::vector<std::string>> level_runs;
        for (const Run& r : plan) {
          const std::string level = bridge::levelName(r.model, r.level);
          const std::string dir = (curve_dir / level / ("seed-" + std::to_string(r.seed))).string();
          level_runs[r.model + "\n" + fmt::format("{:.17g}", r.level)].push_back(dir);
          ++done;
          if (o->resume && fs::exists(fs::path(dir) / "summary.json")) continue;
          bridge::EvalOptions options = setup.options;
          options.seed = static_cast<std::uint64_t>(r.seed);
          options.resume = o->resume;
          options.bridge.noise = base;
          options.bridge.noise.actuation = options.bridge.noise.slip = 0.0;
          options.bridge.noise.drift = options.bridge.noise.localisation = 0.0;
          options.bridge.noise.start = 0.0;
          if (r.level != 0.0) options.bridge.noise.multiplier(r.model, "--sweep") = r.level;
          options.progress = tty && lead;
          if (lead && !o->quiet) {
            std::fprintf(stderr, "[%zu/%zu] %s %s seed %d\n", done, total, curve.c_str(),
                         level.c_str(), r.seed);
          }
          runEvalDistributed(setup, options, dir, mpi.get());
        }
        if (!lead) continue;
        for (const auto& [key, dirs] : level_runs) {
          bridge::RobustnessRow row = bridge::aggregateLevel(dirs);
          row.curve = curve;
          row.model = key.substr(0, key.find('\n'));
          row.level = std::stod(key.substr(key.find('\n') + 1));
          rows.push_back(std::move(row));
        }
      }
    }
    if (!lead) return 0;
    std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
      return std::tie(a.curve, a.model, a.level) < std::tie(b.curve, b.model, b.level);
    });
    bridge::writeRobustnessTable(rows, o->out);
    const auto plots = bridge::writeRobustnessPlots(rows, o->out);
    std::printf("%s\n", fmt::format("{:<22} {:<14} {:>6} {:>22} {:>22} {:>22}", "curve", "model",
                                    "level", "success [95% CI]", "spl", "ndtw")
                            .c_str());
    for (const auto& r : rows) {
      auto cell = [&](const char* m) {
        const auto& e = r.metrics.at(m);
        return fmt::format("{:.3f} [{:.3f}, {:.3f}]", e.mean, e.lo, e.hi);
      };
      std::printf("%s\n", fmt::format("{:<22} {:<14} {:>6g} {:>22} {:>22} {:>22}", r.curve, r.model,
                                      r.level, cell("success"), cell("spl"), cell("ndtw"))
                              .c_str());
    }
    std::printf("table: %s/robustness.csv, %zu plots in %s/plots\n", o->out.c_str(), plots.size(),
                o->out.c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
