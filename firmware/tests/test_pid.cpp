// Velocity PID on a modelled first-order motor: step response, windup recovery,
// derivative on measurement, run-time gain changes without a bump, output limits.
#include <gtest/gtest.h>
#include <math.h>

#include "core/pid.h"
#include "core/robot_defaults.h"
#include "wheel_model.h"

using mitotiani::PidGains;
using mitotiani::PidTuning;
using mitotiani::VelocityPid;
using mitotiani::testing::FirstOrderMotor;
namespace d = mitotiani::defaults;

namespace {
const double kRate = d::kPidRateHz;
const PidGains kGains = {d::kKp, d::kKi, d::kKd, d::kKff};

struct Loop {
  PidTuning tuning;
  VelocityPid pid;
  // No-load speed 1/kff at full duty, as the feed-forward assumes; a load to overcome.
  FirstOrderMotor motor{1.0 / d::kKff, 0.05};
  explicit Loop(const PidGains& g = kGains, float limit = 1.0f) {
    tuning.configure(g, limit);
    pid.start(0, 0);
    motor.load = 1.5;
  }
  int16_t measured() const { return static_cast<int16_t>(lround(motor.speed * 1000.0)); }
  double tick(double setpoint) {
    const int16_t out = pid.update(tuning, static_cast<int16_t>(lround(setpoint * 1000.0)), measured());
    for (int i = 0; i < 10; ++i) motor.step(out / 10000.0, 1.0 / kRate / 10);
    return motor.speed;
  }
  // Seconds until the speed stays within tol of the setpoint (checked over `horizon`).
  double settle_time(double setpoint, double tol, double horizon) {
    double settled_at = -1;
    const int n = static_cast<int>(horizon * kRate);
    for (int i = 0; i < n; ++i) {
      const double w = tick(setpoint);
      if (fabs(w - setpoint) <= tol) {
        if (settled_at < 0) settled_at = i / kRate;
      } else {
        settled_at = -1;
      }
    }
    return settled_at;
  }
};
}  // namespace

TEST(VelocityPid, StepResponseSettlesWithoutSteadyStateError) {
  Loop loop;
  double peak = 0;
  for (int i = 0; i < 200; ++i) peak = fmax(peak, loop.tick(10.0));
  EXPECT_LT(peak, 10.0 * 1.10);                  // overshoot under 10 %
  EXPECT_NEAR(loop.motor.speed, 10.0, 0.02);      // the integral removed the load error
  Loop fresh;
  const double t = fresh.settle_time(10.0, 0.2, 3.0);
  EXPECT_GE(t, 0.0);
  EXPECT_LT(t, 0.6);
}

TEST(VelocityPid, AntiWindupRecoversFromLongSaturation) {
  // Half the duty range: at most ~15 rad/s, so 30 rad/s is out of reach.
  Loop fresh(kGains, 0.5f);
  const double t_fresh = fresh.settle_time(10.0, 0.2, 3.0);

  Loop loop(kGains, 0.5f);
  for (int i = 0; i < 300; ++i) loop.tick(30.0);  // unreachable for 3 s
  EXPECT_TRUE(loop.pid.saturated());
  EXPECT_LE(loop.pid.integral(), static_cast<int32_t>(loop.tuning.limit) << 8);
  const double t_recover = loop.settle_time(10.0, 0.2, 3.0);
  EXPECT_GE(t_recover, 0.0);
  // A wound-up integrator would need seconds to unwind; this one is about as fast as a
  // step from rest.
  EXPECT_LT(t_recover, t_fresh + 0.2);
}

TEST(VelocityPid, DerivativeActsOnMeasurementNotOnSetpointSteps) {
  PidGains g = kGains;
  g.kd = 0.01f;
  PidTuning t;
  t.configure(g, 1.0f);
  VelocityPid pid;
  pid.start(0, 0);
  const int16_t out = pid.update(t, 5000, 0);  // 5 rad/s step, wheel still at rest
  // The sum of feed-forward, P and one step of I with the gains as quantised: no D kick.
  const double expected = t.ff.value() * 5000 + t.p.value() * 5000 + t.i.value() * 5000 / 256.0;
  EXPECT_NEAR(out, expected, 2.0);
  EXPECT_NEAR(expected, (g.kff * 5.0 + g.kp * 5.0 + g.ki * 5.0 / kRate) * 10000.0, 15.0);
  // A change of measurement does act: the wheel speeding up by 1 rad/s in a tick.
  const int16_t out2 = pid.update(t, 5000, 1000);
  const double expected2 = t.ff.value() * 5000 + t.p.value() * 4000 - t.d.value() * 1000 +
                           pid.integral() / 256.0;
  EXPECT_NEAR(out2, expected2, 2.0);
  EXPECT_NEAR(t.d.value(), g.kd * 10.0 * kRate, 0.05);
}

TEST(VelocityPid, GainChangeAtRunTimeDoesNotBump) {
  Loop loop;
  for (int i = 0; i < 200; ++i) loop.tick(8.0);
  const int16_t before = loop.pid.output();
  PidGains g = kGains;
  g.ki = 5.0f * d::kKi;
  loop.tuning.configure(g, 1.0f);
  loop.tick(8.0);
  EXPECT_LT(abs(loop.pid.output() - before), 50);  // under 0.5 % duty
}

TEST(VelocityPid, BumplessStartFromAMovingWheel) {
  PidTuning t;
  t.configure(kGains, 1.0f);
  VelocityPid pid;
  pid.start(4000, 0);  // wheel coasting at 4 rad/s, motor was off
  const int16_t out = pid.update(t, 4000, 4000);
  EXPECT_NEAR(out, t.ff.value() * 4000.0, 1.0);  // feed-forward only: no P, I or D kick
  EXPECT_NEAR(t.ff.value(), d::kKff * 10.0, 0.005);  // (as quantised to Q8)
}

TEST(VelocityPid, OutputStaysWithinTheLimit) {
  Loop loop(kGains, 0.5f);
  for (int i = 0; i < 100; ++i) {
    loop.tick(i % 20 < 10 ? 30.0 : -30.0);
    ASSERT_LE(abs(loop.pid.output()), 5000);
  }
}
