// navbridge: run discrete-graph VLN agents on an embodied robot body.
//
// This program only dispatches: `navbridge NAME ARGS...` replaces itself (execv) with
// libexec/navbridge/navbridge-NAME ARGS..., the program of that one command, which links only
// the libraries the command uses (docs/architecture.md). So `navbridge --help` and `navbridge
// score` load no physics, renderer or libtorch.
//
// Exit status: 0 success, 1 a run-time failure, 2 bad input (files, options).

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "tools/navbridge/commands.h"

namespace {

// The folder of this executable (from /proc/self/exe), with a trailing slash.
std::string selfDir() {
  std::vector<char> buf(4096);
  const ssize_t n = readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n <= 0) return "";
  std::string path(buf.data(), static_cast<std::size_t>(n));
  return path.substr(0, path.rfind('/') + 1);
}

[[noreturn]] void runProgram(const char* name, int argc, char** argv) {
  const std::string program = selfDir() + "../libexec/navbridge/navbridge-" + name;
  std::vector<char*> args;
  args.push_back(const_cast<char*>(program.c_str()));
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  execv(program.c_str(), args.data());
  std::fprintf(stderr, "navbridge: failed: cannot run %s: %s\n", program.c_str(),
               std::strerror(errno));
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && navbridge::tools::findCommand(argv[1]) != nullptr) {
    runProgram(argv[1], argc, argv);
  }
  if (argc >= 2 && argv[1][0] != '-') {
    std::fprintf(stderr, "navbridge: error: unknown command '%s' (navbridge --help lists them)\n",
                 argv[1]);
    return 2;
  }
  // No command given (or an unknown one): the overview, or CLI11's message for the mistake.
  CLI::App app{
      "navbridge: evaluate Matterport3D-graph navigation agents (R2R, RxR, MARVAL) on the\n"
      "navigation graphs and, embodied, on a robot body in mesh scenes.\n"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "navbridge 0.1.0");
  for (const auto& c : navbridge::tools::kCommands) app.add_subcommand(c.name, c.help);
  app.footer("Run `navbridge COMMAND --help` for a command's options.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return 2;
}
