// Fixed-rate scheduling on a free-running microsecond clock (wraps every ~71 min; all
// comparisons are on differences, so the wrap is harmless).
//
// due() is asked from the main loop. Ticks stay on the fixed grid start + k*period, so
// the PID's sample time is exact on average. A tick that starts more than half a period
// after its slot is an overrun (counted); if one or more whole slots were missed they
// are skipped, not run in a burst, and the grid moves to "now".
#pragma once
#include <stdint.h>

namespace mitotiani {

class PeriodicTask {
 public:
  // period_us == 0 disables the task.
  void start(uint32_t now_us, uint32_t period_us) {
    period_us_ = period_us;
    next_us_ = now_us + period_us;
    overruns_ = 0;
  }

  bool enabled() const { return period_us_ != 0; }

  bool due(uint32_t now_us) {
    if (period_us_ == 0) return false;
    const uint32_t late = now_us - next_us_;
    if (static_cast<int32_t>(late) < 0) return false;
    if (late > period_us_ / 2) {
      if (overruns_ != 0xFFFF) ++overruns_;
    }
    if (late >= period_us_) {
      next_us_ = now_us + period_us_;
    } else {
      next_us_ += period_us_;
    }
    return true;
  }

  // Time of the next slot (the SIL steps straight to it).
  uint32_t next_us() const { return next_us_; }
  uint32_t period_us() const { return period_us_; }
  uint16_t overruns() const { return overruns_; }

 private:
  uint32_t period_us_;
  uint32_t next_us_;
  uint16_t overruns_;
};

}  // namespace mitotiani
