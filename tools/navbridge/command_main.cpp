// The main() of one command's program, libexec/navbridge/navbridge-NAME. CMake compiles this file
// once per command with NAVBRIDGE_COMMAND_NAME ("eval") and NAVBRIDGE_COMMAND_ADD (addEval).

#include <cstdio>

#include "tools/navbridge/commands.h"

int main(int argc, char** argv) {
  const navbridge::tools::CommandInfo* info = navbridge::tools::findCommand(NAVBRIDGE_COMMAND_NAME);
  if (info == nullptr) {
    std::fprintf(stderr, "navbridge: internal error: no command %s\n", NAVBRIDGE_COMMAND_NAME);
    return 1;
  }
  return navbridge::tools::runCommand(*info, &navbridge::tools::NAVBRIDGE_COMMAND_ADD, argc, argv);
}
