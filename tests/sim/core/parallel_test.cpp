#include "sim/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace navbridge {
namespace {

TEST(ParallelFor, RunsEveryItemOnceWhateverTheThreads) {
  for (unsigned threads : {0u, 1u, 2u, 7u}) {
    std::vector<int> hits(1000, 0);
    parallelFor(hits.size(), threads, [&](std::size_t k) { hits[k] += static_cast<int>(k); });
    for (std::size_t k = 0; k < hits.size(); ++k) ASSERT_EQ(hits[k], static_cast<int>(k));
  }
  parallelFor(0, 4, [](std::size_t) { FAIL() << "no items, no calls"; });
}

TEST(ParallelFor, AnItemsExceptionReachesTheCallerAndStopsNewItems) {
  for (unsigned threads : {1u, 3u}) {
    std::atomic<int> calls{0};
    try {
      parallelFor(100000, threads, [&](std::size_t k) {
        ++calls;
        if (k == 10) throw std::runtime_error("item 10 failed");
      });
      FAIL() << "the exception was lost";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "item 10 failed");
    }
    EXPECT_LT(calls.load(), 100000);
  }
}

}  // namespace
}  // namespace navbridge
