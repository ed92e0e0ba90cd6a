// Setpoint handling for one wheel: clamp the commanded speed to the speed limit, then
// move the setpoint the PID sees toward it by at most max_accel * dt per tick, so a
// step from the host becomes a ramp the motor can follow. Units: mrad/s.
#pragma once
#include <stdint.h>

#include "hot_path.h"

namespace mitotiani {

class SetpointShaper {
 public:
  // max_speed in mrad/s; max_step = max_accel * dt in mrad/s per tick (>= 1).
  void configure(int16_t max_speed, int16_t max_step) {
    max_speed_ = max_speed;
    max_step_ = max_step < 1 ? 1 : max_step;
    target_ = clamp(target_);
  }

  // Start ramping from `from` (the measured speed, for a bumpless start); the target
  // stays there until set_target().
  void start(int16_t from) {
    current_ = clamp(from);
    target_ = current_;
  }

  void set_target(int16_t target) { target_ = clamp(target); }

  MT_HOT_INLINE int16_t step() {
    const int32_t diff = static_cast<int32_t>(target_) - current_;
    if (diff > max_step_) {
      current_ = static_cast<int16_t>(current_ + max_step_);
    } else if (diff < -max_step_) {
      current_ = static_cast<int16_t>(current_ - max_step_);
    } else {
      current_ = target_;
    }
    return current_;
  }

  int16_t target() const { return target_; }
  int16_t current() const { return current_; }
  int16_t max_speed() const { return max_speed_; }

 private:
  int16_t clamp(int16_t v) const {
    return v > max_speed_ ? max_speed_ : (v < -max_speed_ ? static_cast<int16_t>(-max_speed_) : v);
  }

  int16_t max_speed_;
  int16_t max_step_;
  int16_t target_;
  int16_t current_;
};

}  // namespace mitotiani
