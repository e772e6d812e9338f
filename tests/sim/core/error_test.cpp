// Errors for bad input and internal checks (sim/core/error.h).

#include "sim/core/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "tests/common/input_error.h"

namespace navbridge {
namespace {

using ::testing::HasSubstr;

TEST(InputError, MessageNamesTheSourceTheFieldAndWhatWasWrong) {
  const InputError e("17DRP5sb8fy_connectivity.json", "[12].unobstructed",
                     "expected 38 booleans, got 37");
  EXPECT_STREQ(e.what(),
               "17DRP5sb8fy_connectivity.json: [12].unobstructed: expected 38 booleans, got 37");
  EXPECT_EQ(e.source(), "17DRP5sb8fy_connectivity.json");
  EXPECT_EQ(e.field(), "[12].unobstructed");
  EXPECT_EQ(e.message(), "expected 38 booleans, got 37");
}

TEST(InputError, AnEmptyFieldIsLeftOut) {
  const InputError e("--shard", "", "expected i/K");
  EXPECT_STREQ(e.what(), "--shard: expected i/K");
  EXPECT_EQ(e.field(), "");
}

TEST(InputError, IsARuntimeErrorAndTheTestHelperReadsIt) {
  EXPECT_THROW(throw InputError("a.yaml", "k", "bad"), std::runtime_error);
  EXPECT_EQ(testing::inputErrorOf([] { throw InputError("a.yaml", "k", "bad"); }),
            "a.yaml: k: bad");
  EXPECT_EQ(testing::inputErrorOf([] {}), "");
}

TEST(CheckDeathTest, AFailedCheckAbortsWithFileLineAndMessage) {
  EXPECT_DEATH(NAVBRIDGE_CHECK(1 + 1 == 3, "arithmetic is broken"),
               "internal check failed at .*error_test.cpp:[0-9]+: 1 \\+ 1 == 3: arithmetic is "
               "broken");
  NAVBRIDGE_CHECK(1 + 1 == 2, "never printed");  // a check that holds does nothing
}

}  // namespace
}  // namespace navbridge
