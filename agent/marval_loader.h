#pragma once

// The MARVAL agent's entry points, from a library loaded on first use. MARVAL needs libtorch,
// which costs every process that links it about half a second and 100 MB at start-up; agents
// are made by name at run time (bridge/run/agent_factory.h), so only a run that asks for
// `marval:CHECKPOINT` loads libnavbridge_marval.so (and with it libtorch).
//
// Thread safety: marvalLibrary() may be called from any thread; the library is loaded once.

#include <memory>
#include <string>

#include "agent/agent.h"
#include "agent/marval/config.h"

namespace navbridge::agent::marval {

struct Policy;  // agent/marval/marval_agent.h

/// What agent/marval/marval_agent.h and threads.h offer, as function pointers.
struct Library {
  std::shared_ptr<const Policy> (*load_policy)(const std::string& path);
  const FeatureSettings& (*policy_features)(const Policy& policy);
  std::unique_ptr<Agent> (*make_agent)(std::shared_ptr<const Policy> policy);
  bool (*set_compute_threads)(int torch_threads, int blas_threads);
};

/// Loads libnavbridge_marval.so from the folder of libnavbridge_agent.so (both are built into
/// build/lib). Throws InputError naming `--agent marval:` when the library cannot be loaded,
/// with the loader's message.
const Library& marvalLibrary();

}  // namespace navbridge::agent::marval
