// Tests of bridge/run/vlnce_convert: converting a world's episode sets for a body keeps,
// repairs or drops each episode as validate judges it, writes VLN-CE files that read back to the
// same episodes, puts the start and reference points on the walking surface, and names the
// option for bad input.

#include "bridge/run/vlnce_convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "bridge/graph/nav_graph.h"
#include "bridge/world/world.h"
#include "sim/core/angles.h"
#include "sim/pose.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::inputErrorOf;
using ::testing::HasSubstr;

const std::string kWorlds = navbridge::testing::sourceDir() + "/worlds/";
const std::string kRobots = navbridge::testing::sourceDir() + "/configs/robots/";
// Only the iteration budget ends a query (see the file): a sanitizer build on a loaded machine
// passes the default 5 s guard on this house's hardest hops.
const std::string kPlanner =
    navbridge::testing::sourceDir() + "/tests/common/planner_iterations_only.yaml";

// house0002 (two storeys with stairs): the fetch body meets steps, detours and a start beside
// a bed.
ConvertRequest houseRequest(const std::string& robot) {
  ConvertRequest r;
  r.worlds = {kWorlds + "house0002"};
  r.episode_sets = {"val_seen_r2r", "val_seen_rxr"};
  r.robot = kRobots + robot + ".yaml";
  r.planner = kPlanner;
  r.quiet = true;
  r.threads = 2;
  return r;
}

ValidateRequest validateRequestOf(const ConvertRequest& c) {
  ValidateRequest v;
  static_cast<WorldSource&>(v) = c;
  v.robots = {c.robot};
  v.episode_sets = c.episode_sets;
  v.episodes = c.episodes;
  v.planner = c.planner;
  v.quiet = true;
  v.threads = 1;
  return v;
}

// The conversion of houseRequest(robot), made once for the tests that only read it.
const ConvertResult& converted(const std::string& robot) {
  static std::map<std::string, ConvertResult> results;
  auto it = results.find(robot);
  if (it == results.end()) it = results.emplace(robot, convertEpisodes(houseRequest(robot))).first;
  return it->second;
}

int countOf(const ConvertResult& r, ConvertStatus status) {
  int n = 0;
  for (const auto& e : r.episodes) n += e.status == status ? 1 : 0;
  return n;
}

class VlnceConvert : public navbridge::testing::TempDirTest {};

TEST_F(VlnceConvert, KeepsWhatValidateExecutesAndDropsTheRestWithItsReason) {
  for (const std::string robot : {"vlnce", "locobot", "fetch"}) {
    const ConvertRequest request = houseRequest(robot);
    const ConvertResult& result = converted(robot);
    // validate on its own, on one thread: the same verdicts.
    const std::vector<RobotValidation> validated = runValidation(validateRequestOf(request));
    ASSERT_EQ(validated.size(), 1u);
    const std::vector<PathValidation>& paths = validated[0].paths;
    ASSERT_EQ(result.episodes.size(), paths.size()) << robot;
    ASSERT_FALSE(paths.empty());
    for (std::size_t i = 0; i < paths.size(); ++i) {
      const ConvertedEpisode& e = result.episodes[i];
      ASSERT_EQ(e.instr_id, paths[i].instr_id);
      EXPECT_EQ(e.split, paths[i].split);
      if (paths[i].executable) {
        EXPECT_NE(e.status, ConvertStatus::kDropped) << robot << " " << e.instr_id;
      } else {
        EXPECT_EQ(e.status, ConvertStatus::kDropped) << robot << " " << e.instr_id;
        EXPECT_EQ(e.reason, paths[i].reason) << robot << " " << e.instr_id;
        EXPECT_EQ(e.first_failing_edge, paths[i].first_failing_edge);
        EXPECT_EQ(e.episode_id, -1);
      }
    }
    std::size_t written = 0;
    for (const auto& [split, file] : result.files) written += file.episodes.size();
    EXPECT_EQ(written, result.episodes.size() - countOf(result, ConvertStatus::kDropped));
    if (robot == "vlnce") {
      EXPECT_EQ(countOf(result, ConvertStatus::kKept), static_cast<int>(paths.size()));
    } else {
      // The low bodies cannot climb house0002's stairs.
      EXPECT_GT(countOf(result, ConvertStatus::kDropped), 0) << robot;
      for (const auto& e : result.episodes) {
        if (e.status == ConvertStatus::kDropped) {
          EXPECT_EQ(e.reason, "step") << e.instr_id;
        }
      }
    }
  }
}

TEST_F(VlnceConvert, RepairsAStartWhereTheBodyTouchesTheSceneWithinTheRadiusOnly) {
  const ConvertResult& result = converted("fetch");
  std::set<std::string> repaired;
  for (const auto& e : result.episodes) {
    if (e.status != ConvertStatus::kRepaired) continue;
    repaired.insert(e.instr_id);
    EXPECT_EQ(e.reason, "start-in-collision");
    EXPECT_THAT(e.detail, HasSubstr("the body touches"));
    EXPECT_GT(e.repair_m, 0.0);
    EXPECT_LE(e.repair_m, 0.5 + 1e-9);
  }
  ASSERT_FALSE(repaired.empty()) << "house0002 has starts beside furniture for fetch";
  // With no repair radius the same episodes are dropped, and only they change.
  ConvertRequest strict = houseRequest("fetch");
  strict.repair_radius_m = 0.0;
  const ConvertResult dropped = convertEpisodes(strict);
  ASSERT_EQ(dropped.episodes.size(), result.episodes.size());
  for (std::size_t i = 0; i < result.episodes.size(); ++i) {
    const ConvertedEpisode& e = dropped.episodes[i];
    if (repaired.count(e.instr_id)) {
      EXPECT_EQ(e.status, ConvertStatus::kDropped);
      EXPECT_EQ(e.reason, "start-not-repairable");
      EXPECT_THAT(e.detail, HasSubstr("within 0 m (--repair-radius)"));
    } else {
      EXPECT_EQ(e.status, result.episodes[i].status) << e.instr_id;
    }
  }
}

TEST_F(VlnceConvert, DropsDetoursLongerThanMaxDetour) {
  const ConvertResult& all = converted("fetch");
  ConvertRequest request = houseRequest("fetch");
  request.max_detour = 1.5;
  const ConvertResult limited = convertEpisodes(request);
  int long_detours = 0;
  for (std::size_t i = 0; i < all.episodes.size(); ++i) {
    const ConvertedEpisode& a = all.episodes[i];
    const ConvertedEpisode& b = limited.episodes[i];
    if (a.status != ConvertStatus::kDropped && a.max_plan_ratio > 1.5) {
      ++long_detours;
      EXPECT_EQ(b.status, ConvertStatus::kDropped);
      EXPECT_EQ(b.reason, "detour-too-long");
      EXPECT_FALSE(b.first_failing_edge.empty());
      EXPECT_THAT(b.detail, HasSubstr("(--max-detour 1.5)"));
    } else {
      EXPECT_EQ(b.status, a.status) << a.instr_id;
    }
  }
  EXPECT_GT(long_detours, 0) << "house0002 has detours over 1.5 times the straight walk";
}

TEST_F(VlnceConvert, WrittenFilesReadBackToTheSameEpisodesOnTheWalkingSurface) {
  const ConvertResult& result = converted("fetch");
  writeConversion(result, path("out"));
  const std::vector<ConvertOutput> outputs = conversionOutputs(result, path("out"));
  ASSERT_EQ(outputs.size(), result.files.size() + 2);
  for (const auto& o : outputs) EXPECT_TRUE(o.is_kind(o.path)) << o.path;
  ASSERT_EQ(result.files.size(), 2u);

  const NavGraphSet graphs = loadWorldGraphs({kWorlds + "house0002"});
  const NavGraph& graph = graphs.scan("house0002");
  const std::vector<Episode> episodes =
      loadEpisodes(kWorlds + "house0002/episodes/val_seen_r2r.json");
  std::map<std::int64_t, const ConvertedEpisode*> by_id;
  for (const auto& e : result.episodes) {
    if (e.split == "val_seen_r2r" && e.episode_id >= 0) by_id[e.episode_id] = &e;
  }
  for (const auto& [split, file] : result.files) {
    const VlnceEpisodeFile back =
        loadVlnceEpisodes(path("out/" + split + "/" + split + ".json.gz"));
    ASSERT_EQ(back.episodes.size(), file.episodes.size()) << split;
    for (std::size_t i = 0; i < file.episodes.size(); ++i)
      EXPECT_TRUE(back.episodes[i] == file.episodes[i]) << split << " " << i;
  }
  // Every written R2R episode: the start on the floor under the first node (or within the
  // repair radius of it), the heading of the episode, the goal at the last node's floor.
  const VlnceEpisodeFile& r2r = result.files.at("val_seen_r2r");
  for (const VlnceEpisode& v : r2r.episodes) {
    const ConvertedEpisode& c = *by_id.at(v.episode_id);
    const Episode* e = nullptr;
    for (const auto& x : episodes) {
      if (x.instr_id == c.instr_id) e = &x;
    }
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(v.scan, "house0002");
    EXPECT_EQ(v.scene_id, "mp3d/house0002/house0002.glb");
    EXPECT_EQ(v.trajectory_id, std::stoll(e->path_id));
    EXPECT_EQ(v.instruction.text, e->instruction);
    EXPECT_NEAR(wrapPi(vlnceHeading(v.start_rotation) - e->heading_rad), 0.0, 1e-9);
    const Eigen::Vector3d first = graph.floorPoint(*graph.find(e->path.front()));
    const Eigen::Vector3d last = graph.floorPoint(*graph.find(e->path.back()));
    const double moved = (v.start_W - first).head<2>().norm();
    if (c.status == ConvertStatus::kKept) {
      EXPECT_EQ(moved, 0.0);
    } else {
      EXPECT_NEAR(moved, c.repair_m, 1e-12);
    }
    // The walking surface is within a few centimetres of the graph's floor estimate.
    EXPECT_NEAR(v.start_W.z(), first.z(), 0.1);
    ASSERT_EQ(v.goals.size(), 1u);
    EXPECT_EQ(v.goals[0].radius_m, 3.0);
    EXPECT_EQ((v.goals[0].position_W - last).head<2>().norm(), 0.0);
    EXPECT_EQ(v.goals[0].position_W, v.reference_path_W.back());
    EXPECT_EQ(v.start_W, v.reference_path_W.front());
    EXPECT_EQ(v.reference_path_W.size(), e->path.size());
    ASSERT_TRUE(v.geodesic_distance_m.has_value());
    // The body's plans are at least the straight floor-to-floor hops (R2R's distance, up to
    // the cameras' height differences).
    if (e->distance_m) {
      EXPECT_GE(*v.geodesic_distance_m, *e->distance_m * 0.9);
    }
  }
  // R2R episodes carry tokens of the file's vocabulary; RxR episodes their instruction id and
  // language, and their file no vocabulary.
  ASSERT_TRUE(r2r.instruction_vocab.is_object());
  for (const VlnceEpisode& v : r2r.episodes) {
    ASSERT_TRUE(v.instruction.tokens.has_value());
    EXPECT_EQ(*v.instruction.tokens, instructionTokens(v.instruction.text, r2r.instruction_vocab));
    EXPECT_NE(v.instruction.tokens->front(), kVlnceUnkIndex);
    EXPECT_NE(v.instruction.tokens->front(), kVlncePadIndex);
  }
  EXPECT_TRUE(result.files.at("val_seen_rxr").instruction_vocab.is_null());
  for (const VlnceEpisode& v : result.files.at("val_seen_rxr").episodes) {
    EXPECT_TRUE(v.instruction.instruction_id.has_value());
    EXPECT_TRUE(v.instruction.language.has_value());
    EXPECT_FALSE(v.instruction.tokens.has_value());
  }
}

TEST_F(VlnceConvert, EpisodeIdsAreTheSameForEveryBody) {
  const ConvertResult& vlnce = converted("vlnce");
  const ConvertResult& fetch = converted("fetch");
  ASSERT_EQ(vlnce.episodes.size(), fetch.episodes.size());
  for (std::size_t i = 0; i < vlnce.episodes.size(); ++i) {
    if (fetch.episodes[i].episode_id >= 0) {
      EXPECT_EQ(fetch.episodes[i].episode_id, vlnce.episodes[i].episode_id);
    }
  }
}

TEST_F(VlnceConvert, OneThreadGivesTheSameFilesAsTwo) {
  const ConvertResult& two = converted("fetch");
  ConvertRequest request = houseRequest("fetch");
  request.threads = 1;
  const ConvertResult one = convertEpisodes(request);
  ASSERT_EQ(one.files.size(), two.files.size());
  for (const auto& [split, file] : two.files)
    EXPECT_EQ(vlnceEpisodesJson(one.files.at(split)), vlnceEpisodesJson(file)) << split;
  ASSERT_EQ(one.episodes.size(), two.episodes.size());
  for (std::size_t i = 0; i < one.episodes.size(); ++i)
    EXPECT_EQ(convertedEpisodeJson(one, one.episodes[i]),
              convertedEpisodeJson(two, two.episodes[i]));
  EXPECT_EQ(convertSummaryJson(one), convertSummaryJson(two));
}

TEST_F(VlnceConvert, BadOptionsAreNamed) {
  ConvertRequest r = houseRequest("vlnce");
  r.repair_radius_m = -1.0;
  EXPECT_THAT(inputErrorOf([&] { convertEpisodes(r); }), HasSubstr("--repair-radius"));
  r = houseRequest("vlnce");
  r.max_detour = 0.5;
  EXPECT_THAT(inputErrorOf([&] { convertEpisodes(r); }), HasSubstr("--max-detour"));
  r = houseRequest("vlnce");
  r.goal_radius_m = 0.0;
  EXPECT_THAT(inputErrorOf([&] { convertEpisodes(r); }), HasSubstr("--goal-radius"));
  r = houseRequest("vlnce");
  r.episode_sets.clear();
  EXPECT_THAT(inputErrorOf([&] { convertEpisodes(r); }),
              HasSubstr("--episodes/--episode-set: give the episodes to convert"));
  r = houseRequest("vlnce");
  r.episode_sets = {"no_such_set"};
  EXPECT_THAT(inputErrorOf([&] { convertEpisodes(r); }), HasSubstr("no_such_set"));
  r = houseRequest("vlnce");
  r.robot = kRobots + "absent.yaml";
  EXPECT_THAT(inputErrorOf([&] { convertEpisodes(r); }), HasSubstr("absent.yaml"));
}

}  // namespace
}  // namespace navbridge::bridge
