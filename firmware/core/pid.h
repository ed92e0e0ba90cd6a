// Velocity PID for one wheel, fixed sample time, in integer arithmetic.
//
//   out = kff*setpoint + kp*e + I - kd*d(measurement)/dt,   e = setpoint - measurement
//
// Units: setpoint and measurement in mrad/s, output in duty * 1e-4 (+-10000 = full PWM).
// - Derivative on measurement: a setpoint step does not kick the output.
// - The integral is stored in OUTPUT units (duty, with 8 fraction bits), not as a sum of
//   errors, so changing ki at run time does not make the output jump.
// - Anti-windup: the integral is clamped to the output limit, and it does not grow while
//   the output is saturated in the direction it would push (conditional integration).
// - Bumpless start: start() takes the current measurement, so the first derivative is
//   zero, and the integral begins at the output the motor had (zero when it was off).
#pragma once
#include <stdint.h>

#include "f32_fixed.h"
#include "fixed_gain.h"
#include "hot_path.h"
#include "robot_defaults.h"

namespace mitotiani {

// Held as floats but only copied: configure() converts them from their bits.
struct PidGains {
  float kp;   // duty per rad/s of error
  float ki;   // duty per rad of integrated error
  float kd;   // duty per rad/s^2 of measurement change
  float kff;  // duty per rad/s of setpoint
};

const int16_t kPidFullScale = 10000;  // duty 1.0

// Gains in the loop's integer units, shared by both wheels' PIDs, each with a format
// that fits the schema's range for it (config message):
//   P   kp in [0, 10]  -> kp*10 duty-units per mrad/s             in [0, 100]:   Q8, 16 bit
//   FF  kff in [0, 1]  -> kff*10                                   in [0, 10]:    Q8, 16 bit
//   I   ki in [0, 100] -> ki*10*dt*256 (the integral has 8 fraction bits)
//                                                                   in [0, 2560]:  Q8, 32 bit
//   D   kd in [0, 1]   -> kd*10*rate per mrad/s of change per tick  in [0, 1000]:  Q8, 32 bit
//                         (the change is clamped to +-8 rad/s per tick to stay in 32 bits)
// Precision is ~0.3 % for P and FF at the reference gains, worse only near zero
// (kp = 0.01 is applied as 0.0098); I and D are exact to 1/256.
// Gain units -> Q8 mantissas, computed by the compiler (the sample rate is fixed at build
// time): P and FF 10 * 256, I 10 * 256 * dt * 256 (the integral's fraction bits), D
// 10 * rate * 256; the output limit 1 -> kPidFullScale.
constexpr Factor kPFactor = make_factor(2560.0f);
constexpr Factor kIFactor = make_factor(655360.0f / defaults::kPidRateHz);
constexpr Factor kDFactor = make_factor(2560.0f * defaults::kPidRateHz);
constexpr Factor kLimitFactor = make_factor(static_cast<float>(kPidFullScale));

class PidTuning {
 public:
  static constexpr float kRateHz = defaults::kPidRateHz;

  // output_limit in (0, 1]. Integer arithmetic on the floats' bits only (f32_fixed.h).
  void configure(const PidGains& g, float output_limit) {
    // mrad/s -> duty*1e-4 is a factor 1e4 / 1e3 = 10 on every gain; then Q8.
    p.set(f32_bits(g.kp), kPFactor);
    i.set(f32_bits(g.ki), kIFactor);
    d.set(f32_bits(g.kd), kDFactor);
    ff.set(f32_bits(g.kff), kPFactor);
    limit = static_cast<int16_t>(f32_scale(f32_bits(output_limit), kLimitFactor, kPidFullScale));
    integral_limit = static_cast<int32_t>(limit) << 8;
    const uint32_t e_max = i.is_zero() ? 32767UL : 2147483000UL / static_cast<uint32_t>(i.mantissa());
    i_error_limit = static_cast<int16_t>(e_max >= 32767UL ? 32767UL : e_max);
  }

  FixedGain<8> p;
  FixedGain<8, int32_t> i;
  FixedGain<8, int32_t> d;
  FixedGain<8> ff;
  int16_t limit;           // duty*1e-4
  int32_t integral_limit;  // limit with the integral's 8 fraction bits
  int16_t i_error_limit;   // |error| the I product takes without leaving 32 bits
};

class VelocityPid {
 public:
  void start(int16_t measurement, int16_t current_output) {
    previous_ = measurement;
    integral_ = static_cast<int32_t>(current_output) << 8;
    output_ = current_output;
    saturated_ = false;
  }

  MT_HOT_INLINE int16_t update(const PidTuning& t, int16_t setpoint, int16_t measurement) {
    const int16_t error = clamp16(static_cast<int32_t>(setpoint) - measurement);
    int32_t base = t.ff.apply(setpoint) + t.p.apply(error);
    if (!t.d.is_zero()) {
      int32_t change = static_cast<int32_t>(measurement) - previous_;
      if (change > kMaxChange) change = kMaxChange;
      if (change < -kMaxChange) change = -kMaxChange;
      base -= t.d.apply(static_cast<int16_t>(change));
    }
    previous_ = measurement;

    // The error the I product can take without overflow (only binds for huge ki).
    int16_t i_error = error;
    if (i_error > t.i_error_limit) i_error = t.i_error_limit;
    if (i_error < -t.i_error_limit) i_error = static_cast<int16_t>(-t.i_error_limit);
    const int32_t increment = t.i.apply(i_error);
    const int32_t i_limit = t.integral_limit;
    int32_t integral = integral_ + increment;
    if (integral > i_limit) integral = i_limit;
    if (integral < -i_limit) integral = -i_limit;

    int32_t out = base + (integral >> 8);
    saturated_ = false;
    if (out > t.limit) {
      out = t.limit;
      saturated_ = true;
      if (increment > 0) integral = integral_;
    } else if (out < -t.limit) {
      out = -t.limit;
      saturated_ = true;
      if (increment < 0) integral = integral_;
    }
    integral_ = integral;
    output_ = static_cast<int16_t>(out);
    return output_;
  }

  int16_t output() const { return output_; }
  bool saturated() const { return saturated_; }
  int32_t integral() const { return integral_; }  // duty*1e-4 with 8 fraction bits

 private:
  static const int16_t kMaxChange = 8000;  // mrad/s per tick, keeps the D product in 32 bits

  MT_HOT_INLINE static int16_t clamp16(int32_t x) {
    return static_cast<int16_t>(x > 32767 ? 32767 : (x < -32767 ? -32767 : x));
  }

  int32_t integral_;
  int16_t previous_;
  int16_t output_;
  bool saturated_;
};

}  // namespace mitotiani
