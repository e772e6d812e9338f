// The navbridge dispatcher (tools/navbridge/main.cpp) and what each program loads
// (docs/architecture.md): every command runs through `navbridge NAME`, the scorer and the
// teleport MatterSim module link no simulator library, and only a MARVAL agent loads libtorch.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"
#include "tools/navbridge/commands.h"

namespace navbridge::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

const char* const kHeavy[] = {"libtorch", "libBullet", "libfcl", "libompl", "libOSMesa"};

std::string program(const std::string& name) {
  return binaryDir() + "/libexec/navbridge/navbridge-" + name;
}

// The shared objects a process loaded, from the dynamic loader's trace: one "calling init"
// line each, dlopen'd ones included.
std::string loadedObjects(const std::string& command) {
  const CommandResult r = runCommand("LD_DEBUG=files " + command);
  EXPECT_EQ(r.status, 0) << r.output.substr(r.output.size() > 4000 ? r.output.size() - 4000 : 0);
  std::string out;
  std::size_t start = 0;
  while (start < r.output.size()) {
    std::size_t end = r.output.find('\n', start);
    if (end == std::string::npos) end = r.output.size();
    const std::string line = r.output.substr(start, end - start);
    const std::size_t at = line.find("calling init: ");
    if (at != std::string::npos) out += line.substr(at + 14) + "\n";
    start = end + 1;
  }
  return out;
}

TEST(Programs, TheOverviewListsEveryCommandAndEachHasItsProgram) {
  const CommandResult r = runCommand(navbridgeCommand() + " --help");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const auto& c : tools::kCommands) {
    EXPECT_THAT(r.output, HasSubstr(c.name));
    EXPECT_TRUE(fs::exists(program(c.name))) << program(c.name);
    const CommandResult help = runCommand(navbridgeCommand() + " " + c.name + " --help");
    EXPECT_EQ(help.status, 0) << c.name << ": " << help.output;
    EXPECT_THAT(help.output, HasSubstr(std::string("navbridge ") + c.name)) << c.name;
  }
  EXPECT_THAT(runCommand(navbridgeCommand() + " --version").output, HasSubstr("navbridge 0.1.0"));
}

TEST(Programs, NoOrAnUnknownCommandIsAnInputError) {
  CommandResult r = runCommand(navbridgeCommand());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("subcommand is required"));
  r = runCommand(navbridgeCommand() + " frobnicate --fast");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("unknown command 'frobnicate'"));
  // A command's own bad option: its program answers, with the same exit status as before.
  const std::string demo = sourceDir() + "/worlds/demo_scoring/";
  r = runCommand(navbridgeCommand() + " score --connectivity " + shellQuote(demo + "connectivity") +
                 " --episodes " + shellQuote(demo + "episodes.json") + " --predictions " +
                 shellQuote(demo + "predictions.json") + " --frobnicate");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--frobnicate"));
}

TEST(Programs, TheScorerAndTheTeleportMatterSimLinkNoSimulatorLibrary) {
  std::vector<std::string> files = {program("score"), binaryDir() + "/bin/navbridge"};
  if (fs::is_directory(binaryDir() + "/python")) {  // not in sanitizer builds
    for (const auto& entry : fs::directory_iterator(binaryDir() + "/python")) {
      if (entry.path().filename().string().rfind("MatterSim", 0) == 0) {
        files.push_back(entry.path().string());
      }
    }
  }
  for (const auto& f : files) {
    const CommandResult r = runCommand("ldd " + shellQuote(f));
    ASSERT_EQ(r.status, 0) << f << ": " << r.output;
    for (const char* lib : kHeavy) EXPECT_THAT(r.output, Not(HasSubstr(lib))) << f;
  }
}

class LoadedLibraries : public TempDirTest {};

TEST_F(LoadedLibraries, OnlyAMarvalAgentLoadsLibtorch) {
  const std::string eval = navbridgeCommand() + " eval --world " +
                           shellQuote(sourceDir() + "/worlds/house0001") +
                           " --episode-set val_seen_r2r --max-episodes 1 --quiet --mode ";
  const std::string physics = loadedObjects(eval + "physics --robot " +
                                            shellQuote(sourceDir() + "/configs/robots/vlnce.yaml") +
                                            " --agent oracle --out " + shellQuote(path("physics")));
  EXPECT_THAT(physics, HasSubstr("libBullet"));
  EXPECT_THAT(physics, Not(HasSubstr("libtorch")));
  EXPECT_THAT(physics, Not(HasSubstr("libnavbridge_marval")));
  const std::string marval = loadedObjects(
      eval + "teleport --agent marval:" + shellQuote(sourceDir() + "/agent/models/marval_tiny.pt") +
      " --out " + shellQuote(path("marval")));
  EXPECT_THAT(marval, HasSubstr("libnavbridge_marval"));
  EXPECT_THAT(marval, HasSubstr("libtorch"));
  EXPECT_TRUE(fs::exists(path("marval/summary.json")));
  const std::string score = loadedObjects(
      navbridgeCommand() + " score --connectivity " +
      shellQuote(sourceDir() + "/worlds/demo_scoring/connectivity") + " --episodes " +
      shellQuote(sourceDir() + "/worlds/demo_scoring/episodes.json") + " --predictions " +
      shellQuote(sourceDir() + "/worlds/demo_scoring/predictions.json"));
  EXPECT_THAT(score, HasSubstr("libnavbridge_graph"));
  for (const char* lib : kHeavy) EXPECT_THAT(score, Not(HasSubstr(lib)));
}

}  // namespace
}  // namespace navbridge::testing
