// Setpoint handling: speed clamp and slew (acceleration) limit.
#include <gtest/gtest.h>

#include "core/setpoint_shaper.h"

using mitotiani::SetpointShaper;

TEST(SetpointShaper, RampsAtTheAccelerationLimit) {
  SetpointShaper s;
  s.configure(25000, 1200);  // 25 rad/s, 120 rad/s^2 at 100 Hz
  s.start(0);
  s.set_target(10000);
  int ticks = 0;
  int16_t previous = 0;
  while (s.current() != 10000 && ticks < 100) {
    const int16_t v = s.step();
    EXPECT_LE(v - previous, 1200);
    previous = v;
    ++ticks;
  }
  EXPECT_EQ(ticks, 9);  // ceil(10000 / 1200)
  EXPECT_EQ(s.step(), 10000);
}

TEST(SetpointShaper, ClampsToTheSpeedLimit) {
  SetpointShaper s;
  s.configure(5000, 30000);
  s.start(0);
  s.set_target(20000);
  EXPECT_EQ(s.step(), 5000);
  s.set_target(-20000);
  EXPECT_EQ(s.step(), -5000);
}

TEST(SetpointShaper, StartsFromTheMeasuredSpeed) {
  SetpointShaper s;
  s.configure(25000, 100);
  s.start(3000);
  s.set_target(3000);
  EXPECT_EQ(s.step(), 3000);  // no ramp from zero: the wheel is already there
}

TEST(SetpointShaper, LoweringTheLimitClampsThePendingTarget) {
  SetpointShaper s;
  s.configure(25000, 30000);
  s.start(0);
  s.set_target(20000);
  s.configure(1000, 30000);
  EXPECT_EQ(s.target(), 1000);
}
