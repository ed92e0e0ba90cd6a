// Fixed-rate scheduling: exact grid, overrun counting, missed slots skipped.
#include <gtest/gtest.h>

#include "core/periodic_task.h"

using mitotiani::PeriodicTask;

TEST(PeriodicTask, RunsOnAFixedGrid) {
  PeriodicTask t;
  t.start(0, 10000);
  int runs = 0;
  for (uint32_t now = 0; now <= 100000; now += 100) runs += t.due(now);
  EXPECT_EQ(runs, 10);
  EXPECT_EQ(t.overruns(), 0);
  EXPECT_EQ(t.next_us(), 110000u);
}

TEST(PeriodicTask, LateTickIsCountedAndMissedSlotsAreSkipped) {
  PeriodicTask t;
  t.start(0, 10000);
  EXPECT_TRUE(t.due(10000));
  EXPECT_FALSE(t.due(15000));
  EXPECT_TRUE(t.due(26000));   // 6 ms late: an overrun, but the grid holds
  EXPECT_EQ(t.overruns(), 1);
  EXPECT_EQ(t.next_us(), 30000u);
  EXPECT_TRUE(t.due(75000));   // several slots missed: run once, re-anchor
  EXPECT_EQ(t.overruns(), 2);
  EXPECT_FALSE(t.due(80000));
  EXPECT_EQ(t.next_us(), 85000u);
}

TEST(PeriodicTask, SurvivesClockWrap) {
  PeriodicTask t;
  t.start(0xFFFFF000u, 10000);
  EXPECT_FALSE(t.due(0xFFFFFF00u));
  EXPECT_TRUE(t.due(0x00001710u));  // 0xFFFFF000 + 10000 wraps to 0x1710
  EXPECT_EQ(t.overruns(), 0);
}

TEST(PeriodicTask, ZeroPeriodIsDisabled) {
  PeriodicTask t;
  t.start(0, 0);
  EXPECT_FALSE(t.due(1000000));
  EXPECT_FALSE(t.enabled());
}
