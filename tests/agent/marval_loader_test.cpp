// Loading the MARVAL library on demand (agent/marval_loader.h): marvalLibrary() finds
// libnavbridge_marval.so beside libnavbridge_agent.so, loads it once, and hands out its entry
// table. This test does not link the library (tests/CMakeLists.txt), so it starts unloaded.

#include "agent/marval_loader.h"

#include <dlfcn.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "sim/core/error.h"
#include "tests/common/test_data.h"

namespace navbridge::agent::marval {
namespace {

using ::testing::HasSubstr;

TEST(MarvalLoader, LoadsTheLibraryOnceAndReturnsItsEntryTable) {
  const std::string file = testing::binaryDir() + "/lib/libnavbridge_marval.so";
  // Nothing has asked for MARVAL yet (this is the program's first test, and ctest runs each
  // test in a process of its own): the library is not loaded.
  ASSERT_EQ(dlopen(file.c_str(), RTLD_NOW | RTLD_NOLOAD), nullptr);
  std::vector<const Library*> seen(4, nullptr);
  std::vector<std::thread> threads;
  for (auto& s : seen) threads.emplace_back([&s] { s = &marvalLibrary(); });
  for (auto& t : threads) t.join();
  for (const Library* s : seen) EXPECT_EQ(s, seen[0]);
  // The table is the one the library's entry point returns.
  void* lib = dlopen(file.c_str(), RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(lib, nullptr) << "marvalLibrary() did not load libnavbridge_marval.so";
  using Entry = const Library* (*)();
  const auto entry = reinterpret_cast<Entry>(dlsym(lib, "navbridge_marval_library"));
  ASSERT_NE(entry, nullptr);
  EXPECT_EQ(entry(), seen[0]);
  dlclose(lib);
  const Library& m = *seen[0];
  EXPECT_NE(m.load_policy, nullptr);
  EXPECT_NE(m.policy_features, nullptr);
  EXPECT_NE(m.make_agent, nullptr);
  EXPECT_NE(m.set_compute_threads, nullptr);
}

TEST(MarvalLoader, ItsFunctionsReportBadInputAsInputErrors) {
  try {
    marvalLibrary().load_policy(testing::sourceDir() + "/README.md");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a MARVAL checkpoint"));
  }
}

}  // namespace
}  // namespace navbridge::agent::marval
