// The oracles off the graph (agent/lowlevel_oracle.h) on every bundled world, in physics mode
// with the VLN-CE body: the acceptance bar is continuous SR >= 0.95 with no fall and no stuck
// episode. The full sets are measured in docs/eval.md ("Oracles"); the test runs the first
// kEpisodes R2R episodes of each world's validation set.

#include "agent/lowlevel_oracle.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/run/evaluation.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "tests/common/test_data.h"

namespace navbridge::agent {
namespace {

constexpr std::size_t kEpisodes = 12;

struct Case {
  std::string world;
  std::string set;
  bool waypoint;
};

class OracleOnBundledWorld : public ::testing::TestWithParam<Case> {};

TEST_P(OracleOnBundledWorld, ReachesTheGoalWithoutFallOrStuck) {
  const Case& c = GetParam();
  const std::string dir = navbridge::testing::sourceDir() + "/worlds/" + c.world;
  const sim::BodySpec body =
      sim::loadBodySpec(navbridge::testing::sourceDir() + "/configs/robots/vlnce.yaml");
  const bridge::EvalWorlds worlds = bridge::EvalWorlds::fromWorldDirs({dir}, body, true, true);
  bridge::WorldLoadOptions wo;
  wo.load_mesh = false;
  const bridge::World w = bridge::loadWorld(dir, wo);
  std::vector<bridge::Episode> episodes = bridge::loadEpisodes(w.episodesPath(c.set));
  ASSERT_GE(episodes.size(), kEpisodes);
  episodes.resize(kEpisodes);
  bridge::BridgeConfig cfg;
  cfg.mode = bridge::BridgeMode::kPhysics;
  bridge::EpisodeRunner runner(worlds.world(w.name()), cfg);
  double success = 0.0;
  for (const auto& e : episodes) {
    std::unique_ptr<Agent> oracle;
    if (c.waypoint) {
      oracle = std::make_unique<WaypointOracleAgent>();
    } else {
      oracle = std::make_unique<LowLevelOracleAgent>();
    }
    const bridge::EpisodeRecord r = runner.run(e, *oracle, bridge::episodeSeed(1, e.instr_id));
    success += r.continuous.success;
    EXPECT_EQ(r.end, bridge::EpisodeEnd::kStop) << e.instr_id << " " << r.stop_reason;
    EXPECT_FALSE(r.fell) << e.instr_id;
    EXPECT_FALSE(r.stuck) << e.instr_id << " at action " << r.stuck_action;
    EXPECT_EQ(r.action_space, c.waypoint ? "waypoint" : "lowlevel");
  }
  EXPECT_GE(success / static_cast<double>(episodes.size()), 0.95);
}

INSTANTIATE_TEST_SUITE_P(
    Worlds, OracleOnBundledWorld,
    ::testing::Values(
        Case{"house0001", "val_seen_r2r", false}, Case{"house0002", "val_seen_r2r", false},
        Case{"house0003", "val_seen_r2r", false}, Case{"house0004", "val_unseen_r2r", false},
        Case{"house0005", "val_unseen_r2r", false}, Case{"house0001", "val_seen_r2r", true},
        Case{"house0002", "val_seen_r2r", true}, Case{"house0003", "val_seen_r2r", true},
        Case{"house0004", "val_unseen_r2r", true}, Case{"house0005", "val_unseen_r2r", true}),
    [](const auto& p) { return p.param.world + (p.param.waypoint ? "_waypoint" : "_lowlevel"); });

}  // namespace
}  // namespace navbridge::agent
