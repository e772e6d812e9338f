// The entry point agent/marval_loader.cpp looks up after loading this library.

#include "agent/marval/marval_agent.h"
#include "agent/marval/threads.h"
#include "agent/marval_loader.h"

namespace navbridge::agent::marval {
namespace {

std::unique_ptr<Agent> makeAgent(std::shared_ptr<const Policy> policy) {
  return std::make_unique<MarvalAgent>(std::move(policy));
}

const Library kLibrary{&loadPolicy, &policyFeatures, &makeAgent, &setComputeThreads};

}  // namespace
}  // namespace navbridge::agent::marval

extern "C" __attribute__((visibility("default"))) const navbridge::agent::marval::Library*
navbridge_marval_library() {
  return &navbridge::agent::marval::kLibrary;
}
