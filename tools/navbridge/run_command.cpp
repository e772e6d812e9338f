#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include <fmt/format.h>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

const CLI::Validator& seedDigits() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
          return "expected an integer in [0, 18446744073709551615], got " + text;
        return "";
      },
      "UINT64");
  return check;
}

CLI::Validator finiteIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0.0;
        std::size_t used = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || !std::isfinite(v) || v < lo || v > hi) {
          return fmt::format("expected a number in [{}, {}], got {}", lo, hi, text);
        }
        return "";
      },
      fmt::format("FLOAT in [{} - {}]", lo, hi));
}

const CLI::Validator& threadCount() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 9 &&
                            text.find_first_not_of("0123456789") == std::string::npos;
        if (!digits || std::stoul(text) > kMaxThreads) {
          return fmt::format("expected 0 (all cores) to {} threads, got {}", kMaxThreads, text);
        }
        return "";
      },
      "UINT");
  return check;
}

namespace {

std::string& commandLineStore() {
  static std::string line;
  return line;
}

std::string shellWord(const std::string& arg) {
  const bool plain = !arg.empty() && arg.find_first_not_of(
                                         "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                         "0123456789_./=:,+-@%") == std::string::npos;
  if (plain) return arg;
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

const std::string& commandLine() { return commandLineStore(); }

int runCommand(const CommandInfo& info, Command (*add)(CLI::App&), int argc, char** argv) {
  CLI::App app{info.help, std::string("navbridge ") + info.name};
  Command run = add(app);
  // Options end up in JSON records (paths, ids, the agent command), which must be UTF-8.
  for (int i = 1; i < argc; ++i) {
    if (!validUtf8(argv[i])) {
      const InputError e("command line", "argument " + std::to_string(i),
                         "invalid UTF-8 in \"" + escapeInvalidUtf8(argv[i]) +
                             "\" (names, ids and paths must be UTF-8)");
      std::fprintf(stderr, "navbridge: error: %s\n", e.what());
      return 2;
    }
  }
  std::string& line = commandLineStore();
  line = std::string("navbridge ") + info.name;
  for (int i = 1; i < argc; ++i) line += " " + shellWord(argv[i]);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    return run();
  } catch (const InputError& e) {
    std::fprintf(stderr, "navbridge: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "navbridge: failed: %s\n", e.what());
    return 1;
  }
}

}  // namespace navbridge::tools
