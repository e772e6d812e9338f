#include "bridge/graph/episodes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "bridge/graph/nav_graph.h"
#include "sim/core/error.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/input_error.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::vpId;
using ::testing::HasSubstr;

using navbridge::testing::inputErrorOf;

const std::string kR2R = R"([
  {"distance": 2.0, "scan": "grid", "path_id": 7, "path": [")" +
                         vpId(0) + R"(", ")" + vpId(1) + R"(", ")" + vpId(2) + R"("],
   "heading": 1.5, "instructions": ["go right", "walk two metres", "move along"]},
  {"scan": "grid", "path_id": 8, "path": [")" +
                         vpId(4) + R"("], "heading": 0,
   "instructions": ["stay"]}
])";

TEST(Episodes, R2RExpandsInstructions) {
  const auto eps = parseEpisodes(kR2R, "R2R_val.json");
  ASSERT_EQ(eps.size(), 4u);
  EXPECT_EQ(eps[0].instr_id, "7_0");
  EXPECT_EQ(eps[2].instr_id, "7_2");
  EXPECT_EQ(eps[2].instruction, "move along");
  EXPECT_EQ(eps[3].instr_id, "8_0");
  EXPECT_EQ(eps[0].path.size(), 3u);
  EXPECT_DOUBLE_EQ(eps[0].heading_rad, 1.5);
  EXPECT_DOUBLE_EQ(*eps[0].distance_m, 2.0);
  EXPECT_FALSE(eps[3].distance_m.has_value());
  EXPECT_EQ(eps[1].source, "R2R_val.json");
  EXPECT_EQ(eps[1].field, "[0]");
}

TEST(Episodes, RxRJsonAndJsonLines) {
  const std::string line1 = R"({"instruction_id": 12, "path_id": 3, "scan": "grid", "path": [")" +
                            vpId(0) + R"(", ")" + vpId(4) +
                            R"("], "heading": 0.5, "instruction": "go", "language": "en-US", )"
                            R"("split": "val_unseen", "annotator_id": 1, "edit_distance": 0.1})";
  const std::string line2 = R"({"instruction_id": 13, "path_id": 3, "scan": "grid", "path": [")" +
                            vpId(0) +
                            R"("], "heading": 0.5, "instruction": "stay", "language": "hi-IN"})";
  const auto lines = parseEpisodes(line1 + "\n\n" + line2 + "\n", "rxr_val_unseen_guide.jsonl");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].instr_id, "12");
  EXPECT_EQ(lines[0].path_id, "3");
  EXPECT_EQ(lines[0].language, "en-US");
  EXPECT_EQ(lines[0].split, "val_unseen");
  EXPECT_EQ(lines[1].language, "hi-IN");
  const auto array = parseEpisodes("[" + line1 + "," + line2 + "]", "rxr.json");
  EXPECT_EQ(array.size(), 2u);
  EXPECT_THAT(inputErrorOf([&] { parseEpisodes(line1 + "\n{oops\n", "rxr.jsonl"); }),
              HasSubstr("rxr.jsonl: line 2: malformed JSON"));
}

TEST(Episodes, BadInput) {
  EXPECT_THAT(inputErrorOf([] { parseEpisodes("", "e.json"); }), HasSubstr("e.json: empty file"));
  EXPECT_THAT(inputErrorOf([] { parseEpisodes("[]", "e.json"); }),
              HasSubstr("e.json: no episodes"));
  EXPECT_THAT(inputErrorOf([] { parseEpisodes("[{\"scan\": \"s\"}]", "e.json"); }),
              HasSubstr("e.json: [0]: not an episode"));
  EXPECT_THAT(inputErrorOf([] {
                parseEpisodes(R"([{"path_id": 1, "scan": "s", "path": [], "instructions": ["a"]}])",
                              "e.json");
              }),
              HasSubstr("e.json: [0].path: empty path"));
  EXPECT_THAT(inputErrorOf([] {
                parseEpisodes(R"([{"path_id": 1, "scan": "s", "path": ["a"], "heading": "north",
                                   "instructions": ["a"]}])",
                              "e.json");
              }),
              HasSubstr("e.json: [0].heading: expected a number, got a string"));
  EXPECT_THAT(inputErrorOf([] {
                parseEpisodes(
                    R"([{"path_id": 1, "scan": "s", "path": ["a", 3], "instructions": ["a"]}])",
                    "e.json");
              }),
              HasSubstr("[0].path[1]: expected a string, got a number"));
  EXPECT_THAT(inputErrorOf([] {
                parseEpisodes(R"([{"path_id": 1, "path": ["a"], "instructions": ["a"]}])",
                              "e.json");
              }),
              HasSubstr("e.json: [0].scan: missing field"));
  EXPECT_THAT(
      inputErrorOf([] {
        parseEpisodes(
            R"([{"path_id": 1, "scan": "s", "path": ["a"], "heading": 0, "instructions": ["a"]},
                                  {"path_id": 1, "scan": "s", "path": ["a"], "heading": 0, "instructions": ["a"]}])",
            "e.json");
      }),
      HasSubstr("e.json: [1]: duplicate instruction id 1_0"));
  EXPECT_THAT(inputErrorOf([] { parseEpisodes("{\"episodes\": 3", "e.json"); }),
              HasSubstr("malformed JSON"));
}

TEST(Episodes, ValidateAgainstGraphs) {
  NavGraphSet set;
  set.add(navbridge::testing::makeGraph("grid",
                                        {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}},
                                        {{0, 1}, {1, 2}, {0, 3}, {3, 4}}, {4}));
  auto eps = parseEpisodes(kR2R, "R2R_val.json");
  EXPECT_THAT(inputErrorOf([&] { validateEpisodes(eps, set); }),
              HasSubstr("R2R_val.json: [1].path[0]: viewpoint " + vpId(4) +
                        " is excluded from the connectivity graph"));
  eps[0].path[1] = "nope";
  EXPECT_THAT(inputErrorOf([&] { validateEpisodes(eps, set); }),
              HasSubstr("R2R_val.json: [0].path[1]: unknown viewpoint nope in scan grid"));
  eps[0].scan = "other";
  EXPECT_THAT(inputErrorOf([&] { validateEpisodes(eps, set); }),
              HasSubstr("R2R_val.json: [0].scan: unknown scan other"));
}

TEST(Episodes, R2RNeedsAHeadingRxRDoesNot) {
  const std::string r2r =
      R"([{"scan": "grid", "path_id": 8, "path": ["a"], "instructions": ["x"]}])";
  EXPECT_EQ(inputErrorOf([&] { parseEpisodes(r2r, "R2R_val.json"); }),
            "R2R_val.json: [0].heading: missing field");
  const std::string rxr =
      R"([{"instruction_id": 3, "scan": "grid", "path": ["a"], "instruction": "x"}])";
  EXPECT_EQ(parseEpisodes(rxr, "rxr.json").at(0).heading_rad, 0.0);
}

TEST(Episodes, ReferenceHopsMustBeEdges) {
  NavGraphSet set;
  set.add(navbridge::testing::makeGraph("grid",
                                        {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}},
                                        {{0, 1}, {1, 2}, {0, 3}, {3, 4}}));
  auto eps = parseEpisodes(kR2R, "R2R_val.json");
  EXPECT_NO_THROW(validateReferenceHops(eps, set));
  eps[3].path = {vpId(0), vpId(0), vpId(2)};  // a repeat is fine, 0 -> 2 is no edge
  EXPECT_EQ(inputErrorOf([&] { validateReferenceHops(eps, set); }),
            "R2R_val.json: instr_id 8_0: path[2]: the reference hop " + vpId(0) + " -> " + vpId(2) +
                " is not an edge of scan grid's graph (reference paths must follow edges; "
                "`navbridge validate` lists such paths)");
}

TEST(Predictions, R2RSubmissionFormat) {
  const auto p = parsePredictions(
      R"([{"instr_id": "7_0", "trajectory": [["a", 0.5, 0.0], ["a", 1.0, 0.0], ["b", 1.0, -0.5]]},
          {"instr_id": "7_1", "trajectory": [["a", 0, 0]]}])",
      "sub.json");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].viewpoints, (std::vector<std::string>{"a", "a", "b"}));
  EXPECT_EQ(p[0].headings_rad, (std::vector<double>{0.5, 1.0, 1.0}));
  EXPECT_EQ(p[0].elevations_rad[2], -0.5);
  const auto q = parsePredictions(R"({"instruction_id": 12, "path": ["a", "b"]}
{"instruction_id": 13, "path": ["c"]})",
                                  "rxr.jsonl");
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].instr_id, "12");
  EXPECT_TRUE(q[0].headings_rad.empty());
}

TEST(Predictions, BadInput) {
  EXPECT_THAT(inputErrorOf([] { parsePredictions("", "sub.json"); }),
              HasSubstr("sub.json: empty file"));
  EXPECT_THAT(inputErrorOf([] {
                parsePredictions(R"([{"instr_id": "1_0", "trajectory": []}])", "sub.json");
              }),
              HasSubstr("sub.json: [0].trajectory: empty trajectory"));
  EXPECT_THAT(
      inputErrorOf([] {
        parsePredictions(R"([{"instr_id": "1_0", "trajectory": [["a", 0]]}])", "sub.json");
      }),
      HasSubstr("sub.json: [0].trajectory[0]: expected [viewpoint, heading, elevation], got 2"));
  EXPECT_THAT(inputErrorOf([] {
                parsePredictions(R"([{"instr_id": "1_0", "trajectory": [["a", 0, null]]}])",
                                 "sub.json");
              }),
              HasSubstr("sub.json: [0].trajectory[0][2]: expected a number, got null"));
  EXPECT_THAT(inputErrorOf([] {
                parsePredictions(R"([{"instr_id": "1_0", "trajectory": [["a", 0, 0]]},
                                    {"instr_id": "1_0", "trajectory": [["a", 0, 0]]}])",
                                 "sub.json");
              }),
              HasSubstr("sub.json: [1].instr_id: duplicate instr_id 1_0"));
  EXPECT_THAT(
      inputErrorOf([] { parsePredictions(R"([{"trajectory": [["a", 0, 0]]}])", "sub.json"); }),
      HasSubstr("sub.json: [0].instr_id: missing field"));
  EXPECT_THAT(inputErrorOf([] { parsePredictions(R"({"a": 1})", "sub.json"); }),
              HasSubstr("sub.json: record 1.instr_id: missing field"));
}

}  // namespace
}  // namespace navbridge::bridge
