// Fuzzes the episode reader (R2R JSON, RxR JSON / JSON Lines): parse or InputError, nothing else.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "bridge/graph/episodes.h"
#include "sim/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto episodes = navbridge::bridge::parseEpisodes(text, "fuzz_episodes.json");
    for (const auto& e : episodes) {
      if (e.path.empty() || e.instr_id.empty()) std::abort();
    }
  } catch (const navbridge::InputError&) {
  }
  return 0;
}
