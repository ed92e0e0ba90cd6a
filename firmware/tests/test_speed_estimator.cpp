// Speed estimation from encoder edges: accurate at low and high speed, decays to zero.
#include <gtest/gtest.h>

#include "core/robot_defaults.h"
#include "core/fast_divide.h"
#include "core/speed_estimator.h"
#include "wheel_model.h"

using mitotiani::SpeedEstimator;
using mitotiani::testing::EncodedWheel;

namespace {
const uint32_t kTickUs = 10000;

struct Rig {
  EncodedWheel wheel;
  SpeedEstimator est;
  uint32_t t = 0;
  Rig() {
    est.reset(0, 0);
  }
  double tick(double speed) {
    t += kTickUs;
    wheel.run(speed, t);
    return est.update(wheel.decoder.count(), wheel.decoder.last_edge_us(), t) * 1e-3;
  }
};

void expect_tracks(double speed, double rel_tol) {
  Rig rig;
  for (int i = 0; i < 100; ++i) rig.tick(speed);  // settle past the first edges
  for (int i = 0; i < 200; ++i) {
    const double est = rig.tick(speed);
    ASSERT_NEAR(est, speed, fabs(speed) * rel_tol + 0.001) << "tick " << i;
  }
}
}  // namespace

// 0.3 rad/s is ~45 counts/s: most 10 ms windows hold no edge at all, so a counts-per-
// window estimate would read 0 or 0.67 rad/s; timing the edges gets it right.
TEST(SpeedEstimator, AccurateAtLowSpeed) { expect_tracks(0.3, 0.01); }
TEST(SpeedEstimator, AccurateAtLowSpeedBackwards) { expect_tracks(-0.3, 0.01); }
TEST(SpeedEstimator, AccurateAtHighSpeed) { expect_tracks(25.0, 0.005); }
TEST(SpeedEstimator, AccurateAtHighSpeedBackwards) { expect_tracks(-25.0, 0.005); }

TEST(SpeedEstimator, DecaysAndTimesOutToZeroWhenTheWheelStops) {
  Rig rig;
  for (int i = 0; i < 50; ++i) rig.tick(2.0);
  double previous = rig.tick(0.0);
  bool reached_zero = false;
  for (int i = 1; i <= 30; ++i) {
    const double est = rig.tick(0.0);
    EXPECT_LE(est, previous + 1e-9);  // never rises while no edges come
    previous = est;
    if (est == 0.0) {
      reached_zero = true;
      EXPECT_LE(i * kTickUs, 260000u);  // within the 250 ms timeout (+1 tick)
      break;
    }
  }
  EXPECT_TRUE(reached_zero);
}

TEST(SpeedEstimator, SaturatesInsteadOfOverflowing) {
  SpeedEstimator est;
  est.reset(0, 0);
  EXPECT_EQ(est.update(100000, 10, 10000), 32767);
  EXPECT_EQ(est.update(-100000, 20, 20000), -32767);
}

TEST(FastDivide, MatchesIntegerDivisionAndSaturates) {
  uint32_t seed = 12345;
  for (int i = 0; i < 200000; ++i) {
    seed = seed * 1664525u + 1013904223u;
    const uint32_t n = seed;
    seed = seed * 1664525u + 1013904223u;
    const uint32_t d = (seed >> (seed & 15)) | 1u;
    const uint32_t exact = n / d;
    const uint16_t q = mitotiani::divide_saturated(n, d);
    if (exact >= 0xFFFF) {
      ASSERT_EQ(q, 0xFFFF) << n << " / " << d;
    } else if (d <= 0x7FFF) {
      ASSERT_EQ(q, exact) << n << " / " << d;  // exact for 15-bit divisors
    } else {
      ASSERT_NEAR(q, exact, exact * 1e-4 + 1.0) << n << " / " << d;  // scaled divisors
    }
  }
}
