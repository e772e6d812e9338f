// End-to-end tests of parallel and distributed runs: threads, shards and merge, MPI ranks, and a
// run killed with SIGKILL and resumed.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "sim/core/json_input.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

extern char** environ;

namespace navbridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

const std::string kWorlds = navbridge::testing::sourceDir() + "/worlds";
const std::string kVlnce = navbridge::testing::sourceDir() + "/configs/robots/vlnce.yaml";

std::string nb() { return navbridge::testing::navbridgeCommand(); }

// Physics runs of the noisy oracle (wrong moves and recoveries) on a two-storey world.
std::vector<std::string> evalArgs() {
  return {"eval",          "--quiet",      "--world",       kWorlds + "/house0002",
          "--episode-set", "val_seen_r2r", "--episode-set", "train_r2r",
          "--agent",       "noisy:0.3",    "--mode",        "physics",
          "--robot",       kVlnce};
}

std::string evalCommand(const std::string& extra) {
  std::string c = nb();
  for (const auto& a : evalArgs()) c += " " + shellQuote(a);
  return c + " " + extra;
}

std::size_t countLines(const std::string& file) {
  if (!fs::exists(file)) return 0;
  const std::string text = readFileText(file);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

class ScaleCli : public navbridge::testing::TempDirTest {
 protected:
  // The uninterrupted single-thread run every other run must equal, made once for the suite.
  static void SetUpTestSuite() {
    // Per process: ctest runs each test of the suite in its own process, in parallel.
    ref_ =
        (fs::temp_directory_path() / ("navbridge_ScaleCli_reference_" + std::to_string(getpid())))
            .string();
    fs::remove_all(ref_);
    const auto r = runCommand(evalCommand("--threads 1 --out " + shellQuote(ref_)));
    ref_ok_ = r.status == 0;
    if (!ref_ok_) std::fprintf(stderr, "reference run failed:\n%s\n", r.output.c_str());
  }
  static void TearDownTestSuite() { fs::remove_all(ref_); }
  void SetUp() override {
    TempDirTest::SetUp();
    ASSERT_TRUE(ref_ok_) << "the reference run failed";
  }
  static std::string ref(const std::string& name) { return ref_ + "/" + name; }
  void expectSameRun(const std::string& dir) const {
    EXPECT_EQ(readFileText(dir + "/episodes.jsonl"), readFileText(ref("episodes.jsonl"))) << dir;
    EXPECT_EQ(readFileText(dir + "/summary.json"), readFileText(ref("summary.json"))) << dir;
  }
  static std::string ref_;
  static bool ref_ok_;
};

std::string ScaleCli::ref_;
bool ScaleCli::ref_ok_ = false;

TEST_F(ScaleCli, AnyNumberOfThreadsGivesTheSameRun) {
  EXPECT_GT(countLines(ref("episodes.jsonl")), 100u);
  for (int n : {2, 3}) {
    const std::string dir = path("threads" + std::to_string(n));
    const auto r =
        runCommand(evalCommand("--threads " + std::to_string(n) + " --out " + shellQuote(dir)));
    ASSERT_EQ(r.status, 0) << r.output;
    expectSameRun(dir);
  }
}

TEST_F(ScaleCli, MergedShardsEqualTheUnshardedRun) {
  std::string parts;
  std::size_t lines = 0;
  for (int i = 0; i < 3; ++i) {
    const std::string dir = path("shard" + std::to_string(i));
    const auto r =
        runCommand(evalCommand("--shard " + std::to_string(i) + "/3 --out " + shellQuote(dir)));
    ASSERT_EQ(r.status, 0) << r.output;
    lines += countLines(dir + "/episodes.jsonl");
    EXPECT_GT(countLines(dir + "/episodes.jsonl"), 10u) << "shards are unbalanced";
    parts += " " + shellQuote(dir);
  }
  EXPECT_EQ(lines, countLines(ref("episodes.jsonl")));
  // Merge order does not matter, and merging a shard twice adds nothing.
  auto r = runCommand(nb() + " merge" + parts + " " + shellQuote(path("shard0")) + " --out " +
                      shellQuote(path("merged")));
  ASSERT_EQ(r.status, 0) << r.output;
  expectSameRun(path("merged"));
}

TEST_F(ScaleCli, MergeRefusesDifferentSettingsAndUnfinishedRuns) {
  auto r = runCommand(evalCommand("--shard 0/2 --out " + shellQuote(path("a"))));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(evalCommand("--shard 1/2 --seed 2 --out " + shellQuote(path("b"))));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(nb() + " merge " + shellQuote(path("a")) + " " + shellQuote(path("b")) +
                 " --out " + shellQuote(path("m")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path("b") + "/summary.json: seed: differs from"));
  fs::remove(path("b/summary.json"));
  r = runCommand(nb() + " merge " + shellQuote(path("a")) + " " + shellQuote(path("b")) +
                 " --out " + shellQuote(path("m")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("the run has not finished"));
  r = runCommand(evalCommand("--shard 2/2 --out " + shellQuote(path("c"))));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--shard: expected i/K with 0 <= i < K"));
}

TEST_F(ScaleCli, MpiRanksGiveTheSameRunAsOneProcess) {
  const std::string mpiexec = NAVBRIDGE_MPIEXEC;
  if (mpiexec.empty()) GTEST_SKIP() << "navbridge was built without MPI (libopenmpi-dev absent)";
  // As root (CI), OpenMPI needs to be told that this is intended.
  const auto r = runCommand(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
      "OMPI_MCA_rmaps_base_oversubscribe=1 " +
      shellQuote(mpiexec) + " --oversubscribe -np 2 " +
      evalCommand("--mpi --out " + shellQuote(path("mpi"))));
  ASSERT_EQ(r.status, 0) << r.output;
  expectSameRun(path("mpi"));
  EXPECT_TRUE(fs::exists(path("mpi/shards/rank-1-of-2/episodes.jsonl")));
}

// Starts the program directly (no shell), so that SIGKILL reaches navbridge itself.
pid_t spawnEval(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::string exe = navbridge::testing::navbridgeExe();
  argv.push_back(exe.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  if (posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

TEST_F(ScaleCli, KilledRunsResumeWithoutLosingOrRepeatingEpisodes) {
  const std::size_t total = countLines(ref("episodes.jsonl"));
  const std::string jsonl = path("killed/episodes.jsonl");
  // Kill at several moments: before the first record, after a few, and well into the run.
  int kills = 0;
  for (std::size_t kill_after : {std::size_t{0}, std::size_t{3}, total / 2, total - 5}) {
    std::vector<std::string> args = evalArgs();
    for (const char* a : {"--threads", "2", "--resume", "--out"}) args.emplace_back(a);
    args.push_back(path("killed"));
    const pid_t pid = spawnEval(args);
    ASSERT_GT(pid, 0);
    bool exited = false;
    for (int i = 0; i < 20000; ++i) {  // at most ~60 s
      if (countLines(jsonl) > kill_after || (kill_after == 0 && fs::exists(jsonl))) break;
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        exited = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
    }
    if (!exited) {
      kill(pid, SIGKILL);
      int status = 0;
      waitpid(pid, &status, 0);
      ++kills;
    }
    // No record is ever written twice, whatever the moment of the kill.
    const auto ids = [&] {
      std::vector<std::string> out;
      const std::string text = fs::exists(jsonl) ? readFileText(jsonl) : "";
      std::size_t start = 0;
      while (start < text.size()) {
        const std::size_t end = text.find('\n', start);
        if (end == std::string::npos) break;
        out.push_back(Json::parse(text.substr(start, end - start)).at("instr_id"));
        start = end + 1;
      }
      return out;
    }();
    std::vector<std::string> sorted = ids;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end())
        << "an episode was written twice";
  }
  EXPECT_GE(kills, 3) << "the run finished before it could be killed";
  const auto r = runCommand(evalCommand("--resume --out " + shellQuote(path("killed"))));
  ASSERT_EQ(r.status, 0) << r.output;
  expectSameRun(path("killed"));
}

}  // namespace
}  // namespace navbridge
