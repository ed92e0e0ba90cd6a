// The two-wheel drive: per wheel speed estimation -> setpoint shaping -> velocity PID,
// plus the link watchdog that turns the motors off when setpoints stop arriving.
// One control tick (tick()) is the hot path: integer arithmetic only. The control rate
// is fixed at build time (robot_defaults.h).
#pragma once
#include <stdint.h>

#include "../hal/hal.h"
#include "hot_path.h"
#include "pid.h"
#include "robot_defaults.h"
#include "setpoint_shaper.h"
#include "speed_estimator.h"

namespace mitotiani {

// The power-up speed and slew limits in the config message's units (mrad/s, 0.1 rad/s^2).
constexpr int16_t kDefaultMaxSpeedMradS = static_cast<int16_t>(defaults::kMaxWheelSpeedRadS * 1000.0f + 0.5f);
constexpr uint16_t kDefaultMaxAccelDeciRadS2 = static_cast<uint16_t>(defaults::kMaxWheelAccelRadS2 * 10.0f + 0.5f);

struct DriveSettings {
  PidGains gains;
  float output_limit;          // duty, (0, 1]
  int16_t max_wheel_speed;     // mrad/s (the config message's unit)
  uint16_t max_wheel_accel;    // 0.1 rad/s^2 (the config message's unit)
  uint16_t watchdog_ms;        // link silence -> motors off
};

class Drive {
 public:
  static constexpr uint32_t kPeriodUs = static_cast<uint32_t>(1e6f / defaults::kPidRateHz + 0.5f);
  static constexpr uint32_t kRateHz = static_cast<uint32_t>(defaults::kPidRateHz + 0.5f);

  void begin(const EncoderReading readings[kWheels]) {
    for (uint8_t w = 0; w < kWheels; ++w) {
      wheels_[w].estimator.reset(readings[w].count, readings[w].last_edge_us);
      wheels_[w].shaper.configure(0, 1);  // until configure(): no motion allowed at all
      wheels_[w].shaper.start(0);
      wheels_[w].pid.start(0, 0);
      wheels_[w].duty = 0;
    }
    enabled_ = false;
    watchdog_stopped_ = false;
    last_command_us_ = 0;
    watchdog_us_ = 0;
  }

  void configure(const DriveSettings& s) {
    tuning_.configure(s.gains, s.output_limit);
    // 0.1 rad/s^2 -> mrad/s per tick: * 100 / rate, rounded (integers: no float library).
    const uint32_t step = (static_cast<uint32_t>(s.max_wheel_accel) * 100u + kRateHz / 2) / kRateHz;
    const int16_t max_step = static_cast<int16_t>(step > 32767u ? 32767u : step);
    for (uint8_t w = 0; w < kWheels; ++w) wheels_[w].shaper.configure(s.max_wheel_speed, max_step);
    // Stop at the last tick that still keeps the silence under watchdog_ms.
    const uint32_t timeout_us = static_cast<uint32_t>(s.watchdog_ms) * 1000UL;
    watchdog_us_ = timeout_us > kPeriodUs ? timeout_us - kPeriodUs : 0;
  }

  // A valid setpoint (mrad/s) arrived at now_us: (re)start the motors if they were off.
  void command(int16_t left, int16_t right, uint32_t now_us) {
    if (!enabled_) {
      for (uint8_t w = 0; w < kWheels; ++w) {
        const int16_t measured = wheels_[w].estimator.speed();
        wheels_[w].shaper.start(measured);
        wheels_[w].pid.start(measured, 0);
      }
      enabled_ = true;
    }
    wheels_[kLeft].shaper.set_target(left);
    wheels_[kRight].shaper.set_target(right);
    last_command_us_ = now_us;
    watchdog_stopped_ = false;
  }

  void stop() {
    enabled_ = false;
    wheels_[kLeft].duty = wheels_[kRight].duty = 0;
  }

  // The control tick; duties (+-kDutyFullScale) are then available from duty().
  // The hot path: < 2,000 cycles on the ATmega328P (benchmarks/firmware_tick_cycles.py).
  MT_HOT_FUNCTION void tick(const EncoderReading readings[kWheels], uint32_t now_us) {
    if (enabled_ && now_us - last_command_us_ >= watchdog_us_) {
      stop();
      watchdog_stopped_ = true;
    }
    step_wheel(wheels_[kLeft], tuning_, enabled_, readings[kLeft], now_us);
    step_wheel(wheels_[kRight], tuning_, enabled_, readings[kRight], now_us);
  }

  bool enabled() const { return enabled_; }
  bool watchdog_stopped() const { return watchdog_stopped_; }
  bool saturated(uint8_t w) const { return enabled_ && wheels_[w].pid.saturated(); }
  int16_t duty(uint8_t w) const { return wheels_[w].duty; }
  int16_t speed(uint8_t w) const { return wheels_[w].estimator.speed(); }      // mrad/s
  int16_t setpoint(uint8_t w) const { return wheels_[w].shaper.current(); }     // mrad/s
  int16_t max_speed() const { return wheels_[kLeft].shaper.max_speed(); }       // mrad/s
  const PidTuning& tuning() const { return tuning_; }
  const VelocityPid& pid(uint8_t w) const { return wheels_[w].pid; }

 private:
  // One wheel's state, together: the step below reaches it through one pointer with
  // constant displacements (cheap on the AVR), where per-part arrays indexed by a wheel
  // number cost an address computation per access.
  struct WheelLoop {
    SpeedEstimator estimator;
    SetpointShaper shaper;
    VelocityPid pid;
    int16_t duty;
  };

  // One wheel's estimate -> setpoint -> PID: one -O2 copy called twice (see hot_path.h;
  // inlining it per wheel costs ~1.7 KB of flash for ~5 % of the tick).
  MT_HOT_FUNCTION static void step_wheel(WheelLoop& w, const PidTuning& tuning, bool enabled,
                                         const EncoderReading& r, uint32_t now_us) {
    const int16_t speed = w.estimator.update(r.count, r.last_edge_us, now_us);
    w.duty = enabled ? w.pid.update(tuning, w.shaper.step(), speed) : 0;
  }

  PidTuning tuning_;
  WheelLoop wheels_[kWheels];
  uint32_t watchdog_us_;
  uint32_t last_command_us_;
  bool enabled_;
  bool watchdog_stopped_;
};

}  // namespace mitotiani
