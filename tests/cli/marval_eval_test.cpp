// The shipped MARVAL checkpoint (agent/models/marval_tiny.pt) on a fixed subset: a change to
// the model code, the tokenizer, the features or the renderer that changes what it does fails
// here (docs/marval.md reports its numbers on the full validation sets).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/core/json_input.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;

class MarvalEvalCli : public navbridge::testing::TempDirTest {};

TEST_F(MarvalEvalCli, TheShippedModelOnTwentyFourEpisodesOfHouse0003) {
  const std::string src = navbridge::testing::sourceDir();
  const auto r = runCommand(
      navbridge::testing::navbridgeCommand() + " eval --quiet --world " +
      shellQuote(src + "/worlds/house0003") +
      " --episode-set val_seen_r2r --mode teleport --max-episodes 24" +
      " --seed 1 --threads 2 --agent marval:" + shellQuote(src + "/agent/models/marval_tiny.pt") +
      " --out " + shellQuote(path("run")));
  ASSERT_EQ(r.status, 0) << r.output;
  const Json s = parseJson(readFileText(path("run/summary.json")), "summary.json");
  EXPECT_EQ(s.at("episodes"), 24);
  // 8 of 24 reached, in 117 moves; SPL and nDTW to 1e-4.
  EXPECT_DOUBLE_EQ(s.at("discrete").at("success").get<double>() * 24.0, 8.0);
  EXPECT_EQ(s.at("outcomes").at("reached"), 117);
  EXPECT_NEAR(s.at("discrete").at("spl").get<double>(), 0.3249, 1e-4);
  EXPECT_NEAR(s.at("discrete").at("ndtw").get<double>(), 0.4773, 1e-4);
}

}  // namespace
}  // namespace navbridge
