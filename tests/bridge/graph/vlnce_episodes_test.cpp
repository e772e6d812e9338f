// Tests of bridge/graph/vlnce_episodes: VLN-CE episode files read and write back exactly, in
// plain and gzipped JSON; the frames and headings follow the derivation in its header (a hand-
// worked example, and a round trip); bad input names the file, episode and field.

#include "bridge/graph/vlnce_episodes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <string>

#include "bridge/graph/nav_graph.h"
#include "sim/core/angles.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::inputErrorOf;
using ::testing::HasSubstr;

// One R2R-CE episode and one RxR-CE episode, as the datasets write them (y-up positions).
const char* kFile = R"({
  "episodes": [
    {"episode_id": 1, "trajectory_id": 4, "scene_id": "mp3d/7y3sRwLe3Va/7y3sRwLe3Va.glb",
     "start_position": [-16.267200469970703, 0.15164250135421753, 0.7195709943771362],
     "start_rotation": [0, 0.3826834323650898, 0, 0.9238795325112867],
     "info": {"geodesic_distance": 6.426806926727295},
     "goals": [{"position": [-12.0, 0.15, 3.25], "radius": 3.0}],
     "reference_path": [[-16.2672, 0.1516, 0.7196], [-14.0, 0.15, 2.0], [-12.0, 0.15, 3.25]],
     "instruction": {"instruction_text": "Walk past the table.", "instruction_tokens": [5, 9, 2]}},
    {"episode_id": "7", "trajectory_id": 2, "scene_id": "mp3d/X/X.glb",
     "start_position": [1.0, 0.0, -2.0], "start_rotation": [0, 0, 0, 1],
     "info": {"geodesic_distance": 1.5, "note": "kept"},
     "goals": [{"position": [1.0, 0.0, -3.5], "radius": 3.0}],
     "reference_path": [[1.0, 0.0, -2.0], [1.0, 0.0, -3.5]],
     "instruction": {"instruction_id": "12", "language": "en-IN", "annotator_id": "3",
                     "edit_distance": 0.07, "instruction_text": "Go ahead."},
     "scene_dataset_config": "mp3d.scene_dataset_config.json"}
  ],
  "instruction_vocab": {"word_list": ["<PAD>", "<UNK>", "walk"]}
})";

class VlnceEpisodes : public navbridge::testing::TempDirTest {};

TEST(VlnceFrames, HabitatIsXThenZThenMinusY) {
  const Eigen::Vector3d p_W(1.0, 2.0, 3.0);
  EXPECT_EQ(habitatFromWorld(p_W), Eigen::Vector3d(1.0, 3.0, -2.0));
  EXPECT_EQ(worldFromHabitat(habitatFromWorld(p_W)), p_W);
}

TEST(VlnceFrames, HeadingsOfHandWorkedRotations) {
  // Identity: the agent looks along -z_H = +y_W, navbridge heading 0.
  EXPECT_NEAR(vlnceHeading({0.0, 0.0, 0.0, 1.0}), 0.0, 1e-12);
  // 90 degrees about +y_H (counter-clockwise from above) turns -z_H to -x_H = -x_W: heading
  // 3pi/2 (facing -x, clockwise from +y).
  const double s = std::sqrt(0.5);
  EXPECT_NEAR(vlnceHeading({0.0, s, 0.0, s}), 1.5 * kPi, 1e-12);
  // -90 degrees about +y_H faces +x_W: heading pi/2; and vlnceRotation(pi/2) is that quaternion.
  EXPECT_NEAR(vlnceHeading({0.0, -s, 0.0, s}), 0.5 * kPi, 1e-12);
  const std::array<double, 4> q = vlnceRotation(0.5 * kPi);
  EXPECT_NEAR(q[0], 0.0, 1e-15);
  EXPECT_NEAR(q[1], -s, 1e-15);
  EXPECT_NEAR(q[2], 0.0, 1e-15);
  EXPECT_NEAR(q[3], s, 1e-15);
  // 180 degrees: facing -y_W, heading pi. A non-unit quaternion is normalised.
  EXPECT_NEAR(vlnceHeading({0.0, 2.0, 0.0, 0.0}), kPi, 1e-12);
  // 45 degrees about +y_H (the first episode of kFile): heading 7pi/4, i.e. towards -x, +y.
  EXPECT_NEAR(vlnceHeading({0.0, 0.3826834323650898, 0.0, 0.9238795325112867}), 1.75 * kPi, 1e-12);
}

TEST(VlnceFrames, HeadingsRoundTripThroughRotations) {
  for (int i = 0; i < 72; ++i) {
    const double h = i * (2.0 * kPi / 72.0);
    const double back = vlnceHeading(vlnceRotation(h));
    EXPECT_NEAR(wrapPi(back - h), 0.0, 1e-12) << "heading " << h;
    // The forward axis in W is (sin h, cos h, 0), as docs/conventions.md says.
    const std::array<double, 4> r = vlnceRotation(h);
    const Eigen::Quaterniond q(r[3], r[0], r[1], r[2]);
    const Eigen::Vector3d f_W = worldFromHabitat(q * Eigen::Vector3d(0.0, 0.0, -1.0));
    EXPECT_NEAR(f_W.x(), std::sin(h), 1e-12);
    EXPECT_NEAR(f_W.y(), std::cos(h), 1e-12);
    EXPECT_NEAR(f_W.z(), 0.0, 1e-12);
  }
}

TEST_F(VlnceEpisodes, ReadsR2rCeAndRxrCeEpisodesInTheWorldFrame) {
  const VlnceEpisodeFile f = parseVlnceEpisodes(kFile, "e.json");
  ASSERT_EQ(f.episodes.size(), 2u);
  const VlnceEpisode& a = f.episodes[0];
  EXPECT_EQ(a.episode_id, 1);
  EXPECT_EQ(a.trajectory_id, 4);
  EXPECT_EQ(a.scan, "7y3sRwLe3Va");
  EXPECT_EQ(a.start_W,
            Eigen::Vector3d(-16.267200469970703, -0.7195709943771362, 0.15164250135421753));
  ASSERT_EQ(a.goals.size(), 1u);
  EXPECT_EQ(a.goals[0].position_W, Eigen::Vector3d(-12.0, -3.25, 0.15));
  EXPECT_EQ(a.goals[0].radius_m, 3.0);
  ASSERT_EQ(a.reference_path_W.size(), 3u);
  EXPECT_EQ(a.reference_path_W[1], Eigen::Vector3d(-14.0, -2.0, 0.15));
  EXPECT_EQ(a.geodesic_distance_m, 6.426806926727295);
  EXPECT_EQ(a.instruction.text, "Walk past the table.");
  EXPECT_EQ(a.instruction.tokens, (std::vector<std::int64_t>{5, 9, 2}));
  EXPECT_FALSE(a.instruction.instruction_id.has_value());
  const VlnceEpisode& b = f.episodes[1];
  EXPECT_EQ(b.episode_id, 7);
  EXPECT_EQ(b.instruction.instruction_id, std::optional<std::string>("12"));
  EXPECT_EQ(b.instruction.language, std::optional<std::string>("en-IN"));
  EXPECT_EQ(b.instruction.extra["edit_distance"], 0.07);
  EXPECT_EQ(b.info_extra["note"], "kept");
  EXPECT_EQ(b.extra["scene_dataset_config"], "mp3d.scene_dataset_config.json");
  EXPECT_EQ(f.instruction_vocab["word_list"][2], "walk");
}

TEST_F(VlnceEpisodes, WriteThenReadGivesTheSameEpisodesPlainAndGzipped) {
  VlnceEpisodeFile f = parseVlnceEpisodes(kFile, "e.json");
  // Digits a text round trip through a short format would lose.
  f.episodes[0].start_W = Eigen::Vector3d(0.1 + 0.2, -1.0 / 3.0, 1e-300);
  f.episodes[0].start_rotation = vlnceRotation(2.0);
  for (const std::string name : {"out.json", "out.json.gz"}) {
    writeVlnceEpisodes(f, path(name));
    const VlnceEpisodeFile back = loadVlnceEpisodes(path(name));
    ASSERT_EQ(back.episodes.size(), f.episodes.size()) << name;
    for (std::size_t i = 0; i < f.episodes.size(); ++i)
      EXPECT_TRUE(back.episodes[i] == f.episodes[i]) << name << " episode " << i;
    EXPECT_EQ(back.instruction_vocab, f.instruction_vocab) << name;
    EXPECT_TRUE(isVlnceEpisodeFile(path(name)));
  }
  // The .gz file is gzip (zlib reads it back to the plain file's text).
  gzFile g = gzopen(path("out.json.gz").c_str(), "rb");
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(gzdirect(g), 0);
  gzclose(g);
  std::ifstream plain(path("out.json"), std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(plain)), {});
  EXPECT_EQ(text, vlnceEpisodesJson(f));
  EXPECT_EQ(readFileText(path("out.json.gz")), text);
  // An episode that differs is not equal (the comparison can fail).
  VlnceEpisode changed = f.episodes[0];
  changed.reference_path_W[1].x() += 1e-12;
  EXPECT_FALSE(changed == f.episodes[0]);
}

TEST_F(VlnceEpisodes, RxrCeFilesHaveNoVocabulary) {
  VlnceEpisodeFile f = parseVlnceEpisodes(kFile, "e.json");
  f.instruction_vocab = Json();
  const std::string text = vlnceEpisodesJson(f);
  EXPECT_EQ(Json::parse(text).count("instruction_vocab"), 0u);
  EXPECT_TRUE(parseVlnceEpisodes(text, "t").instruction_vocab.is_null());
}

TEST(VlnceInstructions, TokenizeAsHabitatDoes) {
  // Lower case, "'s" split off, "," and "?" removed, other punctuation kept as tokens, '-' and
  // digits inside words.
  EXPECT_EQ(tokenizeInstruction("Walk past the sofa's end, then turn-left. Stop at room 2?"),
            (std::vector<std::string>{"walk", "past", "the", "sofa", "'", "s", "end", "then",
                                      "turn-left", ".", "stop", "at", "room", "2"}));
  EXPECT_EQ(tokenizeInstruction("  Go (slowly)!  "),
            (std::vector<std::string>{"go", "(", "slowly", ")!"}));
  EXPECT_TRUE(tokenizeInstruction(" , ? ").empty());
  // Multi-byte UTF-8 stays inside its word.
  EXPECT_EQ(tokenizeInstruction("caf\xC3\xA9 left"),
            (std::vector<std::string>{"caf\xC3\xA9", "left"}));
}

TEST(VlnceInstructions, VocabularyAndTokensAsR2rCeFilesHaveThem) {
  const Json vocab = instructionVocab({"Turn left.", "walk LEFT"});
  EXPECT_EQ(vocab["word_list"],
            Json::array({"<pad>", "<unk>", "<s>", "</s>", ".", "left", "turn", "walk"}));
  EXPECT_EQ(vocab["itos"], vocab["word_list"]);
  EXPECT_EQ(vocab["stoi"]["turn"], 6);
  EXPECT_EQ(vocab["word2idx_dict"], vocab["stoi"]);
  EXPECT_EQ(vocab["num_vocab"], 8);
  EXPECT_EQ(vocab["UNK_INDEX"], kVlnceUnkIndex);
  EXPECT_EQ(vocab["PAD_INDEX"], kVlncePadIndex);
  const std::vector<std::int64_t> tokens = instructionTokens("Walk left, then stop.", vocab);
  ASSERT_EQ(tokens.size(), kVlnceTokenCount);
  EXPECT_EQ(std::vector<std::int64_t>(tokens.begin(), tokens.begin() + 6),
            (std::vector<std::int64_t>{7, 5, 1, 1, 4, 0}));
  EXPECT_EQ(tokens.back(), 0);
  EXPECT_EQ(instructionTokens("walk walk walk", vocab, 2), (std::vector<std::int64_t>{7, 7}));
}

TEST(VlnceGraphEpisodes, StartAndGoalAreTheNearestNodesAndThePathTheShortestBetween) {
  // A corridor 0 - 1 - 2 - 3 with a shortcut 0 - 3 missing, and node 4 excluded beside node 0.
  NavGraphSet graphs;
  graphs.add(navbridge::testing::makeGraph(
      "X", {{0.0, 0.0, 1.5}, {2.0, 0.0, 1.5}, {4.0, 0.0, 1.5}, {6.0, 0.0, 1.5}, {0.1, 0.0, 1.5}},
      {{0, 1}, {1, 2}, {2, 3}, {0, 4}}, {4}));
  VlnceEpisodeFile f = parseVlnceEpisodes(kFile, "e.json.gz");
  VlnceEpisode& a = f.episodes[1];               // scene mp3d/X/X.glb, RxR-CE instruction
  a.start_W = Eigen::Vector3d(0.15, 0.3, 0.02);  // nearest included floor point: node 0
  a.start_rotation = vlnceRotation(0.5 * kPi);
  a.reference_path_W = {a.start_W, Eigen::Vector3d(5.2, -0.4, 0.0)};  // ends nearest node 3
  const std::vector<Episode> episodes =
      graphEpisodesFromVlnce(VlnceEpisodeFile{{a}, Json()}, graphs, "e.json.gz");
  ASSERT_EQ(episodes.size(), 1u);
  const Episode& e = episodes[0];
  using navbridge::testing::vpId;
  EXPECT_EQ(e.path, (std::vector<std::string>{vpId(0), vpId(1), vpId(2), vpId(3)}));
  EXPECT_EQ(e.instr_id, "12");  // the RxR-CE instruction_id
  EXPECT_EQ(e.path_id, "2");
  EXPECT_EQ(e.scan, "X");
  EXPECT_NEAR(e.heading_rad, 0.5 * kPi, 1e-12);
  EXPECT_EQ(e.instruction, "Go ahead.");
  EXPECT_EQ(e.language, "en-IN");
  EXPECT_EQ(e.distance_m, std::optional<double>(1.5));
  EXPECT_EQ(e.source, "e.json.gz");
  EXPECT_EQ(e.field, "episodes[0]");
  // Without an instruction_id the episode_id names it; an empty reference path ends at the goal.
  VlnceEpisode b = a;
  b.instruction.instruction_id.reset();
  b.reference_path_W.clear();
  b.goals[0].position_W = Eigen::Vector3d(2.1, 0.0, 0.0);
  const Episode e2 = graphEpisodesFromVlnce(VlnceEpisodeFile{{b}, Json()}, graphs, "f")[0];
  EXPECT_EQ(e2.instr_id, "7");
  EXPECT_EQ(e2.path, (std::vector<std::string>{vpId(0), vpId(1)}));
  // The continuous goal is the episode's own goal, not the node nearest it.
  ASSERT_TRUE(e2.goal_position.has_value());
  EXPECT_EQ(*e2.goal_position, (std::array<double, 3>{2.1, 0.0, 0.0}));
  // A scan that is not loaded is named with the episode.
  EXPECT_EQ(
      navbridge::testing::inputErrorOf([&] { graphEpisodesFromVlnce(f, graphs, "e.json.gz"); }),
      "e.json.gz: episodes[0].scene_id: scan 7y3sRwLe3Va is not loaded");
}

TEST(VlnceGraphEpisodes, AnUnreachableGoalIsAnInputError) {
  NavGraphSet graphs;
  graphs.add(navbridge::testing::makeGraph("X", {{0.0, 0.0, 1.5}, {9.0, 0.0, 1.5}}, {}));
  VlnceEpisodeFile f = parseVlnceEpisodes(kFile, "e.json.gz");
  f.episodes.erase(f.episodes.begin());
  f.episodes[0].reference_path_W.back() = Eigen::Vector3d(9.0, 0.0, 0.0);
  EXPECT_THAT(navbridge::testing::inputErrorOf([&] { graphEpisodesFromVlnce(f, graphs, "g"); }),
              HasSubstr("g: episodes[0]: the goal's nearest node"));
}

TEST(VlnceGraphEpisodes, OnlyVlnceFilesAreRecognised) {
  EXPECT_TRUE(vlnceEpisodesIn(kFile, "a").has_value());
  EXPECT_FALSE(vlnceEpisodesIn("[{\"path_id\": 1}]", "b").has_value());
  EXPECT_FALSE(vlnceEpisodesIn("{\"instruction_id\": 1}\n{\"instruction_id\": 2}\n", "c"));
  EXPECT_FALSE(vlnceEpisodesIn("{\"instruction_id\": 1}", "d").has_value());
  // A VLN-CE file with a bad episode is an error, not another format.
  EXPECT_THAT(navbridge::testing::inputErrorOf(
                  [&] { vlnceEpisodesIn(R"({"episodes": [{"episode_id": 1}]})", "e"); }),
              HasSubstr("e: episodes[0].trajectory_id: missing field"));
}

// kFile with one edit to its first episode.
std::string edited(const std::string& key, const Json& value) {
  Json doc = Json::parse(kFile);
  if (value.is_null()) {
    doc["episodes"][0].erase(key);
  } else {
    doc["episodes"][0][key] = value;
  }
  return doc.dump();
}

TEST_F(VlnceEpisodes, BadInputNamesTheFileEpisodeAndField) {
  const auto error = [](const std::string& text) {
    return inputErrorOf([&] { parseVlnceEpisodes(text, "e.json.gz"); });
  };
  EXPECT_EQ(error(edited("scene_id", nullptr)), "e.json.gz: episodes[0].scene_id: missing field");
  EXPECT_THAT(error(edited("start_position", Json::array({1.0, 2.0}))),
              HasSubstr("e.json.gz: episodes[0].start_position: expected [x, y, z]"));
  EXPECT_THAT(error(edited("start_rotation", Json::array({0, 0, 0, 0}))),
              HasSubstr("e.json.gz: episodes[0].start_rotation: the quaternion is zero"));
  // A rotation by 90 degrees about x_H points the agent straight up: no heading.
  const double s = std::sqrt(0.5);
  EXPECT_THAT(error(edited("start_rotation", Json::array({s, 0, 0, s}))),
              HasSubstr("episodes[0].start_rotation: the rotation points the agent straight up"));
  EXPECT_THAT(error(edited("goals", Json::array())),
              HasSubstr("episodes[0].goals: expected at least one goal"));
  Json bad_goal = Json::array({{{"position", {0, 0, 0}}, {"radius", -1.0}}});
  EXPECT_THAT(error(edited("goals", bad_goal)),
              HasSubstr("episodes[0].goals[0].radius: expected a positive radius"));
  EXPECT_THAT(error(edited("episode_id", "x1")),
              HasSubstr("episodes[0].episode_id: expected an integer id"));
  EXPECT_THAT(error(edited("episode_id", 7)),
              HasSubstr("episodes[1].episode_id: episode_id 7 is given twice"));
  EXPECT_THAT(error(edited("scene_id", "")), HasSubstr("episodes[0].scene_id: expected a scene"));
  EXPECT_THAT(error(edited("reference_path", Json::array({{0, "a", 0}}))),
              HasSubstr("episodes[0].reference_path[0][1]"));
  EXPECT_THAT(error(edited("instruction", Json::object())),
              HasSubstr("episodes[0].instruction.instruction_text: missing field"));
  EXPECT_THAT(error(R"({"episodes": []})"), HasSubstr("e.json.gz: episodes: the file has no"));
  EXPECT_THAT(error("[]"), HasSubstr("e.json.gz: (top level): expected a VLN-CE episode file"));
  EXPECT_THAT(inputErrorOf([&] { loadVlnceEpisodes(path("absent.json.gz")); }),
              HasSubstr("absent.json.gz"));
  std::ofstream(path("r2r.json")) << "[{\"path_id\": 1}]";
  EXPECT_FALSE(isVlnceEpisodeFile(path("r2r.json")));
}

}  // namespace
}  // namespace navbridge::bridge
