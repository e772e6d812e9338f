#include <cstdio>
#include <exception>
#include <string>

#include "sim/core/error.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {

int runCommand(const CommandInfo& info, Command (*add)(CLI::App&), int argc, char** argv) {
  CLI::App app{info.help, std::string("navbridge ") + info.name};
  Command run = add(app);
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
