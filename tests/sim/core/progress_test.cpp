#include "sim/core/progress.h"

#include <gtest/gtest.h>

namespace navbridge {
namespace {

TEST(ProgressBar, LineShowsTheBarCountRateAndEta) {
  EXPECT_EQ(ProgressBar::line(5, 10, "edges", 2.0, 10), "[=====     ] 5/10 edges  2.50/s  ETA 2 s");
  EXPECT_EQ(ProgressBar::line(0, 4, "episodes", 0.0, 4), "[    ] 0/4 episodes");
  // Finished: the elapsed time instead of an ETA; fast rates without decimals.
  EXPECT_EQ(ProgressBar::line(300, 300, "edges", 10.0, 4), "[====] 300/300 edges  30/s  10 s");
  EXPECT_EQ(ProgressBar::line(1, 100, "maps", 1.0, 4), "[    ] 1/100 maps  1.00/s  ETA 1:39");
}

TEST(ProgressBar, DrawsNothingWhenQuietOrWhenStderrIsNotATerminal) {
  ProgressBar quiet(3, "items", true);
  EXPECT_FALSE(quiet.enabled());
  quiet.update(2);
  quiet.tick();
  EXPECT_EQ(quiet.done(), 3u);
  quiet.update(1);  // smaller values are ignored
  EXPECT_EQ(quiet.done(), 3u);
  quiet.finish();
  quiet.finish();
  ::testing::internal::CaptureStderr();
  {
    ProgressBar bar(2, "items");  // stderr is captured: not a terminal
    EXPECT_FALSE(bar.enabled());
    bar.update(1);
    bar.update(2);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace navbridge
