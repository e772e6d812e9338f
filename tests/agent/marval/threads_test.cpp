// MARVAL's compute threads (agent/marval/threads.h).

#include "agent/marval/threads.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace navbridge::agent::marval {
namespace {

TEST(MarvalThreads, SetsLibtorchsThreads) {
  setComputeThreads(2, 1);
  EXPECT_EQ(torch::get_num_threads(), 2);
  setComputeThreads(1, 1);
  EXPECT_EQ(torch::get_num_threads(), 1);
}

}  // namespace
}  // namespace navbridge::agent::marval
