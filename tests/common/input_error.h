#pragma once

// Checking the messages of bad-input errors in tests.

#include <string>

#include "sim/core/error.h"

namespace navbridge::testing {

/// Runs `f` and returns the message of the InputError it throws, or "" when it throws none.
template <typename F>
std::string inputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace navbridge::testing
