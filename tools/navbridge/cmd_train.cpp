// navbridge train: MARVAL's training recipe from a settings file (bridge/train/marval_train.h).

#include <unistd.h>

#include <cstdio>
#include <memory>

#include "bridge/train/marval_train.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

Command addTrain(CLI::App& app) {
  struct Options {
    std::string config;
    std::string out;
    std::string work_dir;
    int threads = 0;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--config", o->config, "Training settings (configs/agents/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", o->out, "Checkpoint to write (default: the settings' out)");
  app.add_option("--work-dir", o->work_dir,
                 "Generated worlds, feature cache, tokenizer and resumable state (default: the "
                 "settings' work_dir)");
  app.add_option("--threads", o->threads, "Threads (default: the settings' threads)")
      ->check(CLI::Range(1, 256));
  app.add_flag("--quiet", o->quiet, "No progress bars or logs");
  app.footer(
      "Pretrains on synthetic episodes of generated worlds (MLM, progress, constrained and\n"
      "unconstrained action), fine-tunes the token embeddings by behavioural cloning on the\n"
      "bundled worlds' train episodes, then runs DAgger iterations with the expert. Run it again\n"
      "with the same settings to resume where it stopped. Evaluate the checkpoint with\n"
      "`navbridge eval --agent marval:FILE` (docs/marval.md).");
  return [o] {
    bridge::MarvalTrainConfig c = bridge::loadMarvalTrainConfig(o->config);
    if (!o->out.empty()) c.out = o->out;
    if (!o->work_dir.empty()) c.work_dir = o->work_dir;
    if (o->threads > 0) c.threads = o->threads;
    bridge::MarvalTrainOptions options;
    options.quiet = o->quiet;
    const auto summary = bridge::trainMarval(c, options);
    if (!o->quiet) {
      for (const auto& line : summary) std::printf("%s\n", line.c_str());
    }
    return 0;
  };
}

}  // namespace navbridge::tools
