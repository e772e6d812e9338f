// Fuzzes the submission reader (R2R format and JSON Lines): parse or InputError, nothing else.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "bridge/graph/episodes.h"
#include "sim/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto predictions = navbridge::bridge::parsePredictions(text, "fuzz_predictions.json");
    for (const auto& p : predictions) {
      if (p.viewpoints.empty()) std::abort();
      if (!p.headings_rad.empty() && p.headings_rad.size() != p.viewpoints.size()) std::abort();
    }
  } catch (const navbridge::InputError&) {
  }
  return 0;
}
