#include "bridge/run/run_folder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "bridge/episode/record.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;
namespace fx = navbridge::testing;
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

TEST_F(RunFolder, RecoverKeepsEveryCompleteRecordAndNamesABadLineInTheMiddle) {
  const std::string file = path("episodes.jsonl");
  std::string text;
  for (int i = 0; i < 100; ++i) {
    text += (i == 49 ? std::string("{\"instr_id\": \"broken") : recordLine(std::to_string(i), i)) +
            "\n";
  }
  std::ofstream(file) << text;
  try {
    recoverRun(file);
    FAIL() << "a bad line in the middle was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), file);
    EXPECT_EQ(e.field(), "line 50");
    EXPECT_THAT(e.message(), HasSubstr("not an episode record of a navbridge run"));
  }
  EXPECT_EQ(readFileText(file), text) << "the file was changed";
  // Blank lines are no records and lose none; a whole record without its newline is dropped
  // (and run again) like any cut last line.
  const std::string a = recordLine("a", 1.0), b = recordLine("b", 2.0), c = recordLine("c", 3.0);
  std::ofstream(file, std::ios::trunc) << a << "\n\n" << b << "\n" << c;
  EXPECT_EQ(recoverRun(file), (std::set<std::string>{"a", "b"}));
  EXPECT_EQ(readFileText(file), a + "\n\n" + b + "\n");
}

TEST_F(RunFolder, RecoverNamesAFileThatIsNoRunFile) {
  const std::string file = path("episodes.jsonl");
  std::ofstream(file) << "{\"id\": 1, \"path\": []}\n";
  EXPECT_THAT(fx::inputErrorOf([&] { recoverRun(file); }),
              HasSubstr(file + ": line 1: not an episode record of a navbridge run"));
}

TEST_F(RunFolder, SymlinkedRunFilesAreRefusedAndTheirTargetsLeftAlone) {
  const std::string target = path("elsewhere.jsonl");
  const std::string a = recordLine("1_0", 1.0);
  std::ofstream(target) << a << "\n{\"cut";
  fs::create_directories(path("run"));
  fs::create_symlink(target, path("run/episodes.jsonl"));
  EXPECT_THAT(fx::inputErrorOf([&] { recoverRun(path("run/episodes.jsonl")); }),
              HasSubstr("episodes.jsonl: is a symbolic link"));
  EXPECT_THAT(fx::inputErrorOf([&] { refuseSymlinkedRunFiles(path("run")); }),
              HasSubstr(path("run/episodes.jsonl") + ": is a symbolic link"));
  EXPECT_EQ(readFileText(target), a + "\n{\"cut");
  fs::remove(path("run/episodes.jsonl"));
  fs::create_symlink(target, path("run/summary.json.tmp"));
  EXPECT_THAT(fx::inputErrorOf([&] { refuseSymlinkedRunFiles(path("run")); }),
              HasSubstr("summary.json.tmp: is a symbolic link"));
}

TEST_F(RunFolder, OneLockAtATimeAndTheRefusalNamesTheFolderAndTheHolder) {
  {
    const RunFolderLock held(path("run"));
    EXPECT_EQ(readFileText(path("run/.lock")), std::to_string(getpid()) + "\n");
    EXPECT_EQ(fx::inputErrorOf([&] { RunFolderLock again(path("run")); }),
              path("run") + ": the run folder is in use by another navbridge process (pid " +
                  std::to_string(getpid()) + "): wait for it to end, or use another --out");
  }
  EXPECT_NO_THROW(RunFolderLock(path("run")));  // released with its owner
  fs::create_directories(path("linked"));
  fs::create_symlink(path("elsewhere"), path("linked/.lock"));
  EXPECT_THAT(fx::inputErrorOf([&] { RunFolderLock l(path("linked")); }),
              HasSubstr(".lock: is a symbolic link"));
  EXPECT_FALSE(fs::exists(path("elsewhere")));
}

TEST_F(RunFolder, AResumeMustRepeatTheSettingsTheRunStartedWith) {
  const std::string dir = path("run");
  fs::create_directories(dir);
  RunSettings s = {{"mode", "physics"}, {"agent", "oracle"}, {"robot", "vlnce"},
                   {"seed", "1"},       {"noise", ""},       {"max_actions", "30"}};
  EXPECT_NO_THROW(checkResumeSettings(dir, s));  // nothing written yet: a fresh run
  writeRunSettings(dir, s);
  EXPECT_FALSE(fs::exists(dir + "/run.json.tmp"));
  RunSettings back;
  ASSERT_TRUE(readRunSettings(dir, back));
  EXPECT_EQ(back, s);
  EXPECT_NO_THROW(checkResumeSettings(dir, s));
  RunSettings other = s;
  other["robot"] = "fetch";
  EXPECT_EQ(fx::inputErrorOf([&] { checkResumeSettings(dir, other); }),
            dir +
                "/run.json: robot: the run was started with 'vlnce', this resume has 'fetch': "
                "resume with the run's settings, or use another --out");
  other = s;
  other["planner"] = "/p.yaml (fnv1a 0000000000000001)";
  EXPECT_THAT(fx::inputErrorOf([&] { checkResumeSettings(dir, other); }),
              HasSubstr("planner: the run was started with (none), this resume has '/p.yaml"));
  // A folder from before run.json: summary.json's fields, else refused.
  fs::remove(dir + "/run.json");
  std::ofstream(dir + "/episodes.jsonl") << recordLine("1_0", 1.0) << "\n";
  EXPECT_THAT(fx::inputErrorOf([&] { checkResumeSettings(dir, s); }),
              HasSubstr(dir + ": has records but no run.json"));
  std::ofstream(dir + "/summary.json")
      << R"({"episodes": 1, "mode": "physics", "agent": "oracle", "robot": "vlnce", "seed": 1})";
  EXPECT_NO_THROW(checkResumeSettings(dir, s));  // fields summary.json lacks are not compared
  other = s;
  other["seed"] = "7";
  EXPECT_THAT(fx::inputErrorOf([&] { checkResumeSettings(dir, other); }),
              HasSubstr(dir + "/summary.json: seed: the run was started with '1', this resume "
                              "has '7'"));
}

TEST_F(RunFolder, MergeComparesEverySettingButTheShard) {
  const RunSettings a = {{"agent", "oracle"}, {"shard", "0/2"}, {"max_actions", "30"}};
  RunSettings b = a;
  b["shard"] = "1/2";
  EXPECT_NO_THROW(checkSameRunSettings("b/run.json", b, "a/run.json", a));
  b["max_actions"] = "10";
  EXPECT_EQ(fx::inputErrorOf([&] { checkSameRunSettings("b/run.json", b, "a/run.json", a); }),
            "b/run.json: max_actions: '10' differs from '30' in a/run.json: runs of different "
            "settings cannot be merged");
}

TEST_F(RunFolder, ANewOutputFolderIsMissingOrEmpty) {
  EXPECT_NO_THROW(requireNewOutputFolder(path("new"), "--out"));
  fs::create_directories(path("empty"));
  EXPECT_NO_THROW(requireNewOutputFolder(path("empty"), "--out"));
  fs::create_directories(path("full"));
  std::ofstream(path("full/x")) << "mine";
  EXPECT_EQ(fx::inputErrorOf([&] { requireNewOutputFolder(path("full"), "--out"); }),
            "--out: " + path("full") +
                " exists and is not empty: give a new folder (or remove this one first); nothing "
                "there is replaced");
  fs::create_symlink(path("empty"), path("link"));
  EXPECT_THAT(fx::inputErrorOf([&] { requireNewOutputFolder(path("link"), "--out"); }),
              HasSubstr(path("link") + " is a symbolic link"));
}

}  // namespace
}  // namespace navbridge::bridge
