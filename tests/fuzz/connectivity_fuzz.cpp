// Fuzzes the connectivity reader and graph construction: any input must either give a graph
// whose records survive write + parse exactly, or an InputError.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "bridge/graph/nav_graph.h"
#include "sim/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace navbridge;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    auto records = bridge::parseConnectivity(text, "fuzz_connectivity.json");
    const std::string written = bridge::writeConnectivity(records);
    const auto back = bridge::parseConnectivity(written, "written");
    if (back.size() != records.size()) std::abort();
    for (std::size_t i = 0; i < back.size(); ++i) {
      if (back[i].image_id != records[i].image_id || back[i].pose != records[i].pose ||
          back[i].visible != records[i].visible ||
          back[i].unobstructed != records[i].unobstructed || back[i].height != records[i].height ||
          back[i].included != records[i].included) {
        std::abort();
      }
    }
    bridge::NavGraph graph("fuzz", std::move(records), "fuzz_connectivity.json");
    for (int i = 0; i < graph.size() && i < 8; ++i) {
      for (int j = 0; j < graph.size() && j < 8; ++j) {
        const double d = graph.distance(i, j);
        if (d < 0.0) std::abort();
        const auto path = graph.shortestPath(i, j);
        if (d != bridge::kInfDistance && (path.empty() || path.front() != i || path.back() != j)) {
          std::abort();
        }
      }
    }
  } catch (const InputError&) {
  }
  return 0;
}
