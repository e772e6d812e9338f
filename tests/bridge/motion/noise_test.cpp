// Noise models (bridge/motion/noise.h) and their use by the bridge: magnitudes, truncation, level 0
// reproducing the noise-free run exactly, determinism, and the effect of each model.

#include "bridge/motion/noise.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "agent/oracle_agent.h"
#include "bridge/episode/runner.h"
#include "bridge/run/nav_graph_view.h"
#include "bridge/run/robustness.h"
#include "sim/collision.h"
#include "sim/physics.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/house_world.h"
#include "tests/common/input_error.h"
#include "tests/common/scene_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

namespace fx = navbridge::testing;
using ::testing::HasSubstr;

TEST(Noise, TruncatedGaussianStaysWithinItsSigmas) {
  std::mt19937_64 rng(3);
  double sum = 0.0, sum2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double x = truncatedGaussian(rng, 1.0, 0.5, 3.0);
    ASSERT_LE(std::abs(x - 1.0), 1.5 + 1e-12);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 1.0, 0.02);
  EXPECT_NEAR(sd, 0.5 * 0.9866, 0.01);  // a normal cut at 3 sigma keeps 98.7 % of its sigma
  EXPECT_EQ(truncatedGaussian(rng, 2.0, 0.0, 3.0), 2.0);
}

TEST(Noise, MotionErrorsAddUpPerStepAndScaleWithTheMultiplier) {
  NoiseConfig c = locobotNoise();
  c.drift = 0.0;
  std::mt19937_64 rng(5);
  // A 2 m motion is 8 LoCoBot steps: mean 8 * 0.014 m along, sigma sqrt(8) * 0.077 m.
  double sum = 0.0, sum2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const MotionError e = motionError(c, rng, 2.0, 0.0, 1.0, 1.0);
    sum += e.along_m;
    sum2 += e.along_m * e.along_m;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 8 * 0.014, 0.005);
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), std::sqrt(8.0) * 0.077 * 0.9866, 0.01);
  // Off: zero, and no draw is made.
  c.actuation = 0.0;
  std::mt19937_64 a(9), b(9);
  const MotionError z = motionError(c, a, 2.0, 1.0, 1.0, 1.0);
  EXPECT_EQ(z.along_m, 0.0);
  EXPECT_EQ(z.yaw_rad, 0.0);
  EXPECT_EQ(a(), b());
  // Drift: a constant turn rate over the motion.
  c.drift = 1.0;
  const MotionError d = motionError(c, a, 2.0, 0.0, 1.0, -1.0);
  EXPECT_NEAR(d.yaw_rad, -2.0 * c.drift_rad_per_m, 1e-12);
  EXPECT_NEAR(d.across_m, -0.5 * c.drift_rad_per_m * 4.0, 1e-12);
}

TEST(Noise, ShippedProfileEqualsTheBuiltInOne) {
  const NoiseConfig f =
      loadNoiseConfig(navbridge::testing::sourceDir() + "/configs/noise/locobot.yaml");
  const NoiseConfig b = locobotNoise();
  EXPECT_DOUBLE_EQ(f.along_m.mean, b.along_m.mean);
  EXPECT_DOUBLE_EQ(f.across_m.sigma, b.across_m.sigma);
  EXPECT_DOUBLE_EQ(f.yaw_rad.sigma, b.yaw_rad.sigma);
  EXPECT_DOUBLE_EQ(f.turn_yaw_rad.mean, b.turn_yaw_rad.mean);
  EXPECT_DOUBLE_EQ(f.slip_linear_sigma, b.slip_linear_sigma);
  EXPECT_DOUBLE_EQ(f.drift_rad_per_m, b.drift_rad_per_m);
  EXPECT_DOUBLE_EQ(f.localisation_position_sigma_m, b.localisation_position_sigma_m);
  EXPECT_DOUBLE_EQ(f.localisation_yaw_sigma_rad, b.localisation_yaw_sigma_rad);
  EXPECT_DOUBLE_EQ(f.start_radius_m, b.start_radius_m);
  EXPECT_DOUBLE_EQ(f.start_yaw_sigma_rad, b.start_yaw_sigma_rad);
}

// The message of loading a noise profile with this YAML text.
std::string profileError(const std::string& yaml) {
  const std::string path = std::filesystem::temp_directory_path() / "navbridge_noise_test.yaml";
  {
    std::ofstream out(path);
    out << yaml;
  }
  const std::string message = fx::inputErrorOf([&] { loadNoiseConfig(path); });
  std::remove(path.c_str());
  return message;
}

TEST(Noise, ProfileValuesHaveUpperBounds) {
  EXPECT_THAT(profileError("actuation:\n  along_m: {mean: 0, sigma: 1e308}\n"),
              HasSubstr("navbridge_noise_test.yaml: actuation.along_m.sigma: must be <= 10, "
                        "got 1e308"));
  EXPECT_THAT(profileError("actuation:\n  yaw_deg: {mean: 1000, sigma: 1}\n"),
              HasSubstr("actuation.yaw_deg.mean: must be <= 180, got 1000"));
  EXPECT_THAT(profileError("drift:\n  multiplier: 1e308\n"),
              HasSubstr("drift.multiplier: must be <= 100, got 1e308"));
  EXPECT_THAT(profileError("localisation:\n  position_sigma_m: 11\n"),
              HasSubstr("localisation.position_sigma_m: must be <= 10, got 11"));
  EXPECT_THAT(profileError("slip:\n  linear_sigma: 2\n"),
              HasSubstr("slip.linear_sigma: must be <= 1, got 2"));
  EXPECT_THAT(profileError("truncate_sigma: 1e9\n"),
              HasSubstr("truncate_sigma: must be <= 10, got 1e9"));
  EXPECT_EQ(profileError("start:\n  radius_m: 10\n  yaw_sigma_deg: 180\n"), "");
}

TEST(Noise, TheAgentSeesTheBeliefOnlyWhenTheProfileSaysSo) {
  EXPECT_FALSE(NoiseConfig{}.localisation_agent_sees_belief);
  EXPECT_FALSE(locobotNoise().localisation_agent_sees_belief);
  const std::string path = std::filesystem::temp_directory_path() / "navbridge_noise_belief.yaml";
  for (const bool sees : {true, false}) {
    {
      std::ofstream out(path);
      out << "localisation:\n  position_sigma_m: 0.1\n  agent_sees_belief: "
          << (sees ? "true" : "false") << "\n";
    }
    const NoiseConfig c = loadNoiseConfig(path);
    EXPECT_EQ(c.localisation_agent_sees_belief, sees);
    EXPECT_EQ(c.localisation, 1.0);
    // The section turns localisation noise on, as every section does its model.
    EXPECT_FALSE(c.off());
  }
  std::remove(path.c_str());
  EXPECT_THAT(profileError("localisation:\n  agent_sees_belief: 3\n"),
              HasSubstr("navbridge_noise_test.yaml: localisation.agent_sees_belief: expected true "
                        "or false"));
  EXPECT_THAT(profileError("localisation:\n  agent_sees: true\n"),
              HasSubstr("localisation.agent_sees: unknown key (accepted: multiplier, "
                        "position_sigma_m, yaw_sigma_deg, agent_sees_belief)"));
}

TEST(Noise, SweepsParseStrictly) {
  const NoiseSweep s = parseNoiseSweep("actuation=2,0.5,1");
  EXPECT_EQ(s.model, "actuation");
  EXPECT_EQ(s.levels, (std::vector<double>{0.0, 0.5, 1.0, 2.0}));
  EXPECT_THAT(fx::inputErrorOf([] { parseNoiseSweep("actuation"); }),
              HasSubstr("--sweep: expected MODEL=L0,L1,..."));
  EXPECT_THAT(fx::inputErrorOf([] { parseNoiseSweep("actuation=1,-1"); }),
              HasSubstr("level '-1' of actuation is not a multiplier >= 0"));
  EXPECT_THAT(fx::inputErrorOf([] { parseNoiseSweep("actuation=1,1"); }), HasSubstr("given twice"));
  NoiseConfig c;
  EXPECT_THAT(fx::inputErrorOf([&] { c.multiplier("wind", "--sweep"); }),
              HasSubstr("unknown noise model 'wind'"));
  EXPECT_EQ(levelName("drift", 0.0), "none-0");
  EXPECT_EQ(levelName("drift", 1.5), "drift-1.5");
}

using HouseWorld = navbridge::testing::HouseWorld;

Episode episode() {
  Episode e;
  e.instr_id = "1_0";
  e.scan = "house";
  for (int i : {0, 1, 2, 3}) e.path.push_back(fx::vpId(i));
  e.heading_rad = 1.0;
  return e;
}

std::string runJson(const HouseWorld& h, BridgeMode mode, const NoiseConfig& noise,
                    std::uint64_t seed = 11, EpisodeRecord* out = nullptr) {
  const EmbodiedWorld w = h.world();
  BridgeConfig cfg;
  cfg.mode = mode;
  cfg.noise = noise;
  EpisodeRunner runner(w, cfg);
  NavGraphView view(*w.graph);
  agent::OracleAgent oracle(view, episode().path);
  EpisodeRecord r = runner.run(episode(), oracle, seed);
  if (out) *out = r;
  return recordToJson(r);
}

NoiseConfig only(const std::string& model, double level) {
  NoiseConfig n = locobotNoise();
  n.actuation = n.slip = n.drift = n.localisation = n.start = 0.0;
  n.multiplier(model, "test") = level;
  return n;
}

class NoiseModes : public ::testing::TestWithParam<BridgeMode> {};

TEST_P(NoiseModes, LevelZeroIsTheNoiseFreeRunExactly) {
  const HouseWorld h;
  const std::string clean = runJson(h, GetParam(), NoiseConfig{});
  for (const char* m : {"actuation", "slip", "drift", "localisation", "start"})
    EXPECT_EQ(runJson(h, GetParam(), only(m, 0.0)), clean) << m;
}

TEST_P(NoiseModes, EveryModelMovesTheBodyAndIsSeeded) {
  const HouseWorld h;
  const std::string clean = runJson(h, GetParam(), NoiseConfig{});
  std::vector<const char*> models = {"actuation", "drift", "localisation", "start"};
  if (GetParam() == BridgeMode::kPhysics) models.push_back("slip");
  for (const char* m : models) {
    SCOPED_TRACE(m);
    EpisodeRecord r;
    const std::string noisy = runJson(h, GetParam(), only(m, 2.0), 11, &r);
    EXPECT_NE(noisy, clean);
    EXPECT_EQ(runJson(h, GetParam(), only(m, 2.0), 11), noisy) << "same seed, same record";
    EXPECT_NE(runJson(h, GetParam(), only(m, 2.0), 12), noisy) << "another seed, other draws";
    EXPECT_THAT(noisy, HasSubstr("\"noise\":"));
  }
}

INSTANTIATE_TEST_SUITE_P(Embodied, NoiseModes,
                         ::testing::Values(BridgeMode::kKinematic, BridgeMode::kPhysics),
                         [](const auto& p) { return std::string(bridgeModeName(p.param)); });

TEST(Noise, LocalisationErrorShowsInTheCandidatesAndTheRecord) {
  const HouseWorld h;
  EpisodeRecord r;
  runJson(h, BridgeMode::kKinematic, only("localisation", 1.0), 11, &r);
  ASSERT_FALSE(r.actions.empty());
  double total = 0.0;
  for (const auto& a : r.actions) {
    EXPECT_LE(a.localisation_error_m, 3.0 * 0.2 * std::sqrt(2.0) + 1e-9);  // truncated at 3 sigma
    total += a.localisation_error_m;
  }
  EXPECT_GT(total, 0.0);
}

TEST(Noise, TeleportIgnoresNoise) {
  const HouseWorld h;
  EXPECT_EQ(runJson(h, BridgeMode::kTeleport, locobotNoise()),
            runJson(h, BridgeMode::kTeleport, NoiseConfig{}));
}

}  // namespace
}  // namespace navbridge::bridge
