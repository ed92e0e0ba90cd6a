// Test helpers: an ideal encoder on a wheel turning at a given speed, and a first-order
// DC motor (speed responds to duty with one time constant), both in double precision.
#pragma once
#include <math.h>
#include <stdint.h>

#include "core/quadrature.h"
#include "core/robot_defaults.h"

namespace mitotiani {
namespace testing {

const double kCountsPerWheelRev = defaults::kCountsPerMotorRev * static_cast<double>(defaults::kGearRatio);
const double kRadPerCount = 2.0 * M_PI / kCountsPerWheelRev;

// Integrates the wheel angle and emits every quadrature edge it crosses.
class EncodedWheel {
 public:
  EncodedWheel() { decoder.reset(0, 0); }

  // Advance to t_us with the wheel at speed rad/s over the interval.
  void run(double speed, uint32_t t_us) {
    const double t0 = now_us_;
    const double t1 = t_us;
    const double angle1 = angle_ + speed * (t1 - t0) * 1e-6;
    const long c0 = static_cast<long>(floor(angle_ / kRadPerCount));
    const long c1 = static_cast<long>(floor(angle1 / kRadPerCount));
    const long step = c1 > c0 ? 1 : -1;
    for (long c = c0; c != c1; c += step) {
      const long edge = step > 0 ? c + 1 : c;  // count index of the crossed boundary
      const double te = t0 + (edge * kRadPerCount - angle_) / (speed * 1e-6);
      count_ += step;
      static const uint8_t kGray[4] = {0b00, 0b01, 0b11, 0b10};
      decoder.update(kGray[((count_ % 4) + 4) % 4], static_cast<uint32_t>(te));
    }
    angle_ = angle1;
    now_us_ = t1;
  }

  QuadratureDecoder decoder;

 private:
  double angle_ = 0.5 * kRadPerCount;  // start between two edges
  double now_us_ = 0;
  long count_ = 0;
};

// First-order motor at the wheel: tau * dw/dt = gain * duty - w (no-load speed = gain).
struct FirstOrderMotor {
  double gain;   // rad/s at full duty
  double tau_s;  // time constant
  double speed = 0;
  double load = 0;  // rad/s lost to a load (a constant disturbance)
  void step(double duty, double dt) { speed += dt / tau_s * (gain * duty - load - speed); }
};

}  // namespace testing
}  // namespace mitotiani
