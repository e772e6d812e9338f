// End-to-end tests of `navbridge train` and `navbridge eval --agent marval:CHECKPOINT`, with a
// model small enough to train in seconds.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/core/json_input.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

std::string nb() { return navbridge::testing::navbridgeCommand(); }
const std::string kWorlds = navbridge::testing::sourceDir() + "/worlds";

class TrainCli : public navbridge::testing::TempDirTest {
 protected:
  std::string writeSettings(const std::string& extra = "") const {
    const std::string file = path("tiny.yaml");
    std::ofstream(file) << "name: cli_tiny\nseed: 3\nout: " << path("tiny.pt")
                        << "\nwork_dir: " << path("work") << R"(
threads: 2
checkpoint_every: 1
model: {d_model: 32, layers: 1, heads: 2, ff: 64, max_text_tokens: 48}
tokenizer: {vocab_size: 120}
features: {extractor: semantic, width: 24, height: 24}
pretrain:
  worlds: {count: 1, first_seed: 77, r2r: 8, rxr: 2}
  steps: 3
  episodes_per_batch: 2
  mlm_probability: 0.15
finetune:
  worlds: [)" << kWorlds << R"(/house0001]
  steps: 2
  episodes_per_batch: 2
dagger:
  episodes: 3
  steps: 2
  episodes_per_batch: 2
validation:
  worlds: {count: 1, first_seed: 900077, r2r: 4, rxr: 0}
  episodes: 4
)" << extra;
    return file;
  }
};

TEST_F(TrainCli, TrainsResumesAndEvaluates) {
  const std::string settings = writeSettings();
  auto r = runCommand(nb() + " train --config " + shellQuote(settings));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("pretrain: 3 steps"));
  EXPECT_THAT(r.output, HasSubstr("finetune: 2 steps"));
  EXPECT_THAT(r.output, HasSubstr("dagger1: 2 steps"));
  EXPECT_THAT(r.output, HasSubstr("validation SR"));
  ASSERT_TRUE(fs::exists(path("tiny.pt")));
  EXPECT_TRUE(fs::exists(path("work/state/dagger_0.json")));
  const std::string first = readFileText(path("tiny.pt"));

  // Run again: the state says everything is done; the same checkpoint comes out.
  r = runCommand(nb() + " train --config " + shellQuote(settings));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("resuming at stage 3 step 0"));
  EXPECT_EQ(readFileText(path("tiny.pt")), first);

  // Other settings in the same work folder are refused.
  r = runCommand(nb() + " train --config " + shellQuote(writeSettings("max_actions: 9\n")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("holds a run of other settings"));

  // The checkpoint as an agent: views are rendered for it without --render.
  r = runCommand(nb() + " eval --quiet --world " + shellQuote(kWorlds + "/house0004") +
                 " --episode-set val_unseen_r2r --max-episodes 3 --mode teleport --agent marval:" +
                 shellQuote(path("tiny.pt")) + " --out " + shellQuote(path("run")));
  ASSERT_EQ(r.status, 0) << r.output;
  const Json summary = parseJson(readFileText(path("run/summary.json")), "s");
  EXPECT_EQ(summary["episodes"], 3);
  EXPECT_EQ(summary["agent"], "marval:" + path("tiny.pt"));
}

TEST_F(TrainCli, BadSettingsNameTheFileAndKey) {
  const std::string settings = writeSettings("pretrian: {steps: 3}\n");
  auto r = runCommand(nb() + " train --config " + shellQuote(settings));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("tiny.yaml: pretrian: unknown key"));
  r = runCommand(nb() + " train --config " + shellQuote(path("missing.yaml")));
  EXPECT_EQ(r.status, 2);
  r = runCommand(nb() + " train --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.output, HasSubstr("--config"));
  EXPECT_THAT(r.output, HasSubstr("DAgger"));
}

}  // namespace
}  // namespace navbridge
