#pragma once

// Headless Chromium for the tests that look at pages and pictures as a browser draws them.
// scripts/test installs it (NAVBRIDGE_TEST_PACKAGES in scripts/lib.sh); tests skip, saying so,
// where it is absent.

#include <string>

#include "tests/common/run_command.h"

namespace navbridge::testing {

/// The Chromium command on PATH ("chromium" or "chromium-browser"), or "" when none.
inline std::string chromiumBrowser() {
  for (const char* exe : {"chromium", "chromium-browser"}) {
    if (runCommand(std::string("command -v ") + exe + " >/dev/null 2>&1").status == 0) return exe;
  }
  return "";
}

}  // namespace navbridge::testing
