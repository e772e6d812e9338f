// Shards of a run (bridge/run/shard.h): "i/K" parsed strictly, and every id in exactly one
// shard, the same one whatever the order, spread evenly.

#include "bridge/run/shard.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "sim/core/error.h"

namespace navbridge::bridge {
namespace {

using ::testing::HasSubstr;

TEST(Shard, ParsesIndexAndCount) {
  const Shard a = parseShard("0/4");
  EXPECT_EQ(a.index, 0);
  EXPECT_EQ(a.count, 4);
  const Shard b = parseShard("11/12");
  EXPECT_EQ(b.index, 11);
  EXPECT_EQ(b.count, 12);
  const Shard one = parseShard("0/1");
  EXPECT_EQ(one.count, 1);
}

TEST(Shard, BadTextIsAnInputErrorNamingTheOption) {
  for (const char* text : {"", "4", "/4", "1/", "4/4", "5/4", "-1/4", "1/0", "a/4", "1/b", "1/4x",
                           "1.5/4", "0/2000000"}) {
    try {
      parseShard(text);
      ADD_FAILURE() << "'" << text << "' was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), "--shard");
      EXPECT_THAT(e.message(), HasSubstr("expected i/K with 0 <= i < K"));
      EXPECT_THAT(e.message(), HasSubstr(std::string("got '") + text + "'"));
    }
  }
  try {
    parseShard("3/3", "NAVBRIDGE_SHARD");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "NAVBRIDGE_SHARD");
  }
}

TEST(Shard, EveryIdIsInExactlyOneShardAndTheyAreEven) {
  const int k = 4;
  std::vector<int> sizes(k, 0);
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const std::string id = std::to_string(i) + "_" + std::to_string(i % 3);
    int owners = 0;
    for (int s = 0; s < k; ++s) {
      if (inShard(id, {s, k})) {
        ++owners;
        ++sizes[static_cast<std::size_t>(s)];
      }
    }
    ASSERT_EQ(owners, 1) << id;
  }
  for (int size : sizes) EXPECT_NEAR(size, n / k, n / k / 10);  // within 10 % of a quarter
}

TEST(Shard, TheHashIsFixed) {
  // Every process of a job agrees, and a sharded run resumed by a newer navbridge keeps its
  // shards: the memberships are part of the format (FNV-1a, then a 64-bit finaliser).
  EXPECT_TRUE(inShard("anything", {0, 1}));
  EXPECT_TRUE(inShard("", {0, 1}));
  struct Case {
    const char* id;
    int of2, of3, of7;
  };
  for (const Case& c : std::vector<Case>{{"1_0", 1, 0, 2},
                                         {"1_1", 0, 1, 6},
                                         {"1_2", 0, 2, 5},
                                         {"2_0", 1, 0, 6},
                                         {"2_1", 0, 2, 0},
                                         {"house_0001_17", 0, 1, 1},
                                         {"abc", 1, 2, 3}}) {
    const std::pair<int, int> shards[] = {{c.of2, 2}, {c.of3, 3}, {c.of7, 7}};
    for (const auto& [index, count] : shards) {
      for (int s = 0; s < count; ++s) {
        EXPECT_EQ(inShard(c.id, {s, count}), s == index) << c.id << " in " << s << "/" << count;
      }
    }
  }
}

}  // namespace
}  // namespace navbridge::bridge
