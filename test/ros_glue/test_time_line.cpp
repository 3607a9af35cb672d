// The rule that tells a lagging simulated clock from one that jumped back (leavesTimeLine()).
#include "continuum_navigation/ros/conversions.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace continuum_navigation {
namespace ros_glue {
namespace {

/// [s] of a time in integer nanoseconds, as ros::Time::toSec() gives it.
double seconds(std::int64_t ns) { return 1e-9 * static_cast<double>(ns); }

TEST(TimeLine, AClockThatLagsOnTheStepGridStaysOnItsTimeLine) {
  // Stamps and clock on the lock step's 25 ms grid from t = 1 s; the clock lags by 79, 80 or 81
  // steps and never jumped back (highest == now), over a long run: never a left time line, also
  // at a lag of exactly kMaxClockLag, where only rounding decides a comparison with it.
  const std::int64_t dt = 25000000;
  for (std::int64_t k = 0; k < 200000; ++k) {
    const std::int64_t now = 1000000000 + k * dt;
    for (const std::int64_t lag : {79, 80, 81}) {
      const double stamp = seconds(now + lag * dt);
      ASSERT_FALSE(leavesTimeLine(stamp, seconds(now), seconds(now)))
          << "clock " << seconds(now) << " s, lag " << lag << " steps";
    }
  }
}

TEST(TimeLine, AStampFromBeforeAJumpBackLeavesIt) {
  // The clock showed 12 s, then jumped back to 2 s (a looping bag): a frame stamped 12.025 s,
  // still in flight, is of the old time line.
  EXPECT_TRUE(leavesTimeLine(12.025, 2.0, 12.0));
  EXPECT_TRUE(leavesTimeLine(11.0, 2.0, 12.0));
  // A stamp of the new time line, or the new clock lagging within kMaxClockLag: kept.
  EXPECT_FALSE(leavesTimeLine(2.5, 2.0, 12.0));
  EXPECT_FALSE(leavesTimeLine(3.9, 2.0, 12.0));
}

TEST(TimeLine, AJumpBackNoLongerThanTheLagCannotBeToldFromALaggingClock) {
  // Back by 1 s only: a stamp 2.5 s ahead is the clock lagging, as without any jump.
  EXPECT_FALSE(leavesTimeLine(12.5, 10.0, 11.0));
}

TEST(TimeLine, AStampFarAheadIsOfAnotherClock) {
  // A driver stamping wall-clock time (1.8e9 s) into a simulated-time system.
  EXPECT_TRUE(leavesTimeLine(1.8e9, 5.0, 5.0));
  EXPECT_TRUE(leavesTimeLine(5.0 + kMaxLaggingClockLead + 0.025, 5.0, 5.0));
  EXPECT_FALSE(leavesTimeLine(5.0 + kMaxLaggingClockLead - 0.025, 5.0, 5.0));
}

TEST(TimeLine, StampsAtOrBehindTheClockAreOnIt) {
  EXPECT_FALSE(leavesTimeLine(5.0, 5.0, 5.0));
  EXPECT_FALSE(leavesTimeLine(4.0, 5.0, 20.0));
}

}  // namespace
}  // namespace ros_glue
}  // namespace continuum_navigation
