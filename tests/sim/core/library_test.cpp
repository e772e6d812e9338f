// Loading navbridge libraries at run time (sim/core/library.h).

#include "sim/core/library.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/common/test_data.h"

namespace navbridge {
namespace {

using ::testing::HasSubstr;

const void* anchor() { return reinterpret_cast<const void*>(&loadLibraryEntry); }

TEST(Library, AMissingLibraryOrEntryIsNamed) {
  std::string error;
  EXPECT_EQ(loadLibraryEntry(anchor(), "libnavbridge_nothing.so", "entry", error), nullptr);
  // Looked for beside libnavbridge_core.so, in the build's lib folder.
  EXPECT_THAT(error,
              HasSubstr("cannot load " + testing::binaryDir() + "/lib/libnavbridge_nothing.so"));
  error.clear();
  EXPECT_EQ(loadLibraryEntry(anchor(), "libnavbridge_core.so", "no_such_entry", error), nullptr);
  EXPECT_THAT(error, HasSubstr("has no entry point no_such_entry"));
}

TEST(Library, FindsAnEntryOfALibraryBesideItsOwn) {
  std::string error;
  void* entry =
      loadLibraryEntry(anchor(), "libnavbridge_marval.so", "navbridge_marval_library", error);
  EXPECT_NE(entry, nullptr) << error;
}

}  // namespace
}  // namespace navbridge
