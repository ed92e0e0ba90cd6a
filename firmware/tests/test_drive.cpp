// The two-wheel drive: link watchdog timing, stop, and restart.
#include <gtest/gtest.h>

#include "core/drive.h"
#include "core/robot_defaults.h"

using namespace mitotiani;

namespace {
struct Rig {
  Drive drive;
  EncoderReading enc[kWheels] = {{0, 0, 0}, {0, 0, 0}};
  Rig(uint16_t watchdog_ms) {
    drive.begin(enc);
    DriveSettings s = {{defaults::kKp, defaults::kKi, defaults::kKd, defaults::kKff},
                       defaults::kOutputLimit, kDefaultMaxSpeedMradS,
                       kDefaultMaxAccelDeciRadS2, watchdog_ms};
    drive.configure(s);
  }
};
}  // namespace

TEST(Drive, LinkSilenceStopsTheMotorsWithinTheWatchdogTimeout) {
  for (uint16_t watchdog_ms : {50, 300, 1000}) {
    Rig rig(watchdog_ms);
    rig.drive.command(5000, 5000, 0);
    uint32_t stopped_at = 0;
    for (uint32_t t = 10000; t <= 2000000; t += 10000) {
      rig.drive.tick(rig.enc, t);
      if (!rig.drive.enabled()) {
        stopped_at = t;
        break;
      }
      EXPECT_NE(rig.drive.duty(kLeft), 0);
    }
    EXPECT_GT(stopped_at, 0u);
    EXPECT_LE(stopped_at, watchdog_ms * 1000u);             // never later than the timeout
    EXPECT_GE(stopped_at + 10000u, watchdog_ms * 1000u);    // and at most one tick early
    EXPECT_TRUE(rig.drive.watchdog_stopped());
    EXPECT_EQ(rig.drive.duty(kLeft), 0);
    EXPECT_EQ(rig.drive.duty(kRight), 0);
  }
}

TEST(Drive, SetpointsKeepTheWatchdogFed) {
  Rig rig(300);
  for (uint32_t t = 0; t <= 3000000; t += 10000) {
    if (t % 100000 == 0) rig.drive.command(3000, -3000, t);  // 10 Hz stream
    rig.drive.tick(rig.enc, t + 10);
    ASSERT_TRUE(rig.drive.enabled()) << t;
  }
  EXPECT_GT(rig.drive.duty(kLeft), 0);
  EXPECT_LT(rig.drive.duty(kRight), 0);
}

TEST(Drive, NewSetpointAfterAWatchdogStopRestarts) {
  Rig rig(100);
  rig.drive.command(2000, 2000, 0);
  for (uint32_t t = 10000; t <= 200000; t += 10000) rig.drive.tick(rig.enc, t);
  ASSERT_FALSE(rig.drive.enabled());
  rig.drive.command(2000, 2000, 205000);
  EXPECT_TRUE(rig.drive.enabled());
  EXPECT_FALSE(rig.drive.watchdog_stopped());
  rig.drive.tick(rig.enc, 210000);
  EXPECT_GT(rig.drive.duty(kLeft), 0);
}

TEST(Drive, StopTurnsBothMotorsOff) {
  Rig rig(300);
  rig.drive.command(5000, 5000, 0);
  rig.drive.tick(rig.enc, 10000);
  rig.drive.stop();
  rig.drive.tick(rig.enc, 20000);
  EXPECT_FALSE(rig.drive.enabled());
  EXPECT_EQ(rig.drive.duty(kLeft), 0);
  EXPECT_FALSE(rig.drive.watchdog_stopped());
}
