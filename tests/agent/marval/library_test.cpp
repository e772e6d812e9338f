// The entry point of libnavbridge_marval.so (agent/marval/library.cpp): the table that
// agent/marval_loader.cpp hands out holds this library's functions, and its agents are MARVAL
// agents.

#include "agent/marval_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "agent/marval/checkpoint.h"
#include "agent/marval/marval_agent.h"
#include "agent/marval/threads.h"
#include "sim/core/error.h"
#include "tests/common/marval_fixtures.h"
#include "tests/common/test_data.h"

extern "C" const navbridge::agent::marval::Library* navbridge_marval_library();

namespace navbridge::agent::marval {
namespace {

using ::testing::HasSubstr;

TEST(MarvalLibrary, TheEntryTableHoldsThisLibrarysFunctions) {
  const Library* lib = navbridge_marval_library();
  ASSERT_NE(lib, nullptr);
  EXPECT_EQ(lib, navbridge_marval_library());  // one table
  EXPECT_EQ(lib->load_policy, &loadPolicy);
  EXPECT_EQ(lib->policy_features, &policyFeatures);
  EXPECT_EQ(lib->set_compute_threads, &setComputeThreads);
  ASSERT_NE(lib->make_agent, nullptr);
}

TEST(MarvalLibrary, ItsLoadPolicyNamesAMissingFile) {
  try {
    navbridge_marval_library()->load_policy("/nonexistent/m.pt");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "/nonexistent/m.pt");
    EXPECT_THAT(e.what(), HasSubstr("not found"));
  }
}

TEST(MarvalLibrary, ItMakesMarvalAgentsOfAPolicy) {
  if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  const Library* lib = navbridge_marval_library();
  const auto policy = lib->load_policy(testing::sourceDir() + "/agent/models/marval_tiny.pt");
  EXPECT_EQ(&lib->policy_features(*policy), &policy->features);
  const auto agent = lib->make_agent(policy);
  ASSERT_NE(agent, nullptr);
  EXPECT_EQ(agent->name(), "marval");
  EXPECT_NE(dynamic_cast<MarvalAgent*>(agent.get()), nullptr);
  agent->reset({"1_0", "scan", "walk to the sofa", "v", 0.0, 1});
  const Action a =
      agent->act(testing::marval::makeObservation(2, 0.0, policy->config.feature_size, 0.2f));
  EXPECT_TRUE(a.stop || (a.candidate >= 0 && a.candidate < 2));
}

}  // namespace
}  // namespace navbridge::agent::marval
