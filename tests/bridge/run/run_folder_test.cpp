#include "bridge/run/run_folder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <string>

#include "bridge/episode/record.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

using ::testing::HasSubstr;

std::string recordLine(const std::string& id, double ne) {
  EpisodeRecord r;
  r.instr_id = id;
  r.scan = "house";
  r.agent = "oracle";
  r.discrete.navigation_error = ne;
  return recordToJson(r);
}

class RunFolder : public navbridge::testing::TempDirTest {};

TEST_F(RunFolder, RecoverKeepsCompleteRecordsAndDropsACutLastLine) {
  const std::string file = path("episodes.jsonl");
  EXPECT_TRUE(recoverRun(file).empty());  // no file yet
  const std::string a = recordLine("1_0", 1.0), b = recordLine("2_0", 2.0);
  std::ofstream(file) << a << "\n" << b << "\n" << b.substr(0, b.size() / 2);
  EXPECT_EQ(recoverRun(file), (std::set<std::string>{"1_0", "2_0"}));
  EXPECT_EQ(readFileText(file), a + "\n" + b + "\n");
}

TEST_F(RunFolder, ReadRecordLinesKeysByIdAndNamesAConflictingLine) {
  const std::string a = recordLine("1_0", 1.0), b = recordLine("2_0", 2.0);
  std::ofstream(path("r.jsonl")) << b << "\n" << a << "\n\n" << a << "\n";
  std::map<std::string, std::string> lines;
  readRecordLines(path("r.jsonl"), lines);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines.at("1_0"), a);
  std::ofstream(path("c.jsonl")) << a << "\n" << recordLine("1_0", 5.0) << "\n";
  try {
    readRecordLines(path("c.jsonl"), lines);
    FAIL() << "a conflicting record was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path("c.jsonl"));
    EXPECT_EQ(e.field(), "line 2");
    EXPECT_THAT(e.message(), HasSubstr("already in the run with a different record"));
  }
  std::ofstream(path("j.jsonl")) << "{\"no_id\": 1}\n";
  std::map<std::string, std::string> other;
  EXPECT_THROW(readRecordLines(path("j.jsonl"), other), InputError);
}

TEST_F(RunFolder, WriteSortedRecordsWritesInIdOrderAndLeavesNoTemporaryFile) {
  const std::map<std::string, std::string> lines = {{"b", "{\"instr_id\":\"b\"}"},
                                                    {"a", "{\"instr_id\":\"a\"}"}};
  writeSortedRecords(path("s.jsonl"), lines);
  EXPECT_EQ(readFileText(path("s.jsonl")), "{\"instr_id\":\"a\"}\n{\"instr_id\":\"b\"}\n");
  EXPECT_FALSE(std::filesystem::exists(path("s.jsonl.tmp")));
}

}  // namespace
}  // namespace navbridge::bridge
