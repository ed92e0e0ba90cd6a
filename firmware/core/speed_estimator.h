// Wheel speed from encoder counts, accurate from a crawl to full speed ("M/T" method).
//
// Each control tick sees the count and the time of the latest edge. When edges arrived
// since the last estimate, speed = counts / (time between the first and the last of
// those edges' boundaries) — counts per window at high speed, but timed by the edges,
// so a 10 ms window with 5 counts is not quantised to 20 % steps. When no edge arrived,
// the wheel cannot be faster than one count per "time since the last edge": the
// estimate decays to that bound, and to zero after the timeout.
//
// Units: counts in, milli-rad/s out (the protocol's speed unit), integer arithmetic
// only, at most one 32/16 division per wheel and tick (the control tick budget is 2,000
// cycles for both wheels on the ATmega328P).
#pragma once
#include <stdint.h>

#include "fast_divide.h"
#include "hot_path.h"
#include "robot_defaults.h"

namespace mitotiani {

class SpeedEstimator {
 public:
  // (2*pi / counts per wheel revolution) * 1e3 mrad * 1e6 us, from the robot description.
  static const uint32_t kMradUsPerCount = defaults::kMradUsPerCount;
  // No edge for this long means standing still: below one count per 250 ms
  // (0.027 rad/s at the reference wheel) the wheel reads 0.
  static const uint32_t kTimeoutUs = 250000UL;

  void reset(int32_t count, uint32_t last_edge_us) {
    count_ = count;
    edge_us_ = last_edge_us;
    speed_ = 0;
  }

  // One estimate per control tick; returns the speed in mrad/s (saturated to int16).
  MT_HOT_INLINE int16_t update(int32_t count, uint32_t last_edge_us, uint32_t now_us) {
    const int32_t delta = count - count_;
    int32_t counts;
    uint32_t dt;
    if (delta != 0) {
      dt = last_edge_us - edge_us_;
      count_ = count;
      edge_us_ = last_edge_us;
      counts = delta;
    } else {
      dt = now_us - edge_us_;
      if (dt >= kTimeoutUs) speed_ = 0;
      if (speed_ == 0) return 0;
      counts = speed_ > 0 ? 1 : -1;
    }
    if (dt == 0) dt = 1;
    // One division per tick, one copy of it in the code: a new count replaces the
    // estimate; without one, "one count since the last edge" only bounds it.
    const int16_t s = ratio(counts, dt);
    if (delta != 0 || (speed_ > 0 && speed_ > s) || (speed_ < 0 && speed_ < s)) speed_ = s;
    return speed_;
  }

  int16_t speed() const { return speed_; }

 private:
  // counts * k / dt in mrad/s, saturated.
  MT_HOT_INLINE int16_t ratio(int32_t counts, uint32_t dt_us) const {
    const bool negative = counts < 0;
    uint32_t n = static_cast<uint32_t>(negative ? -counts : counts);
    if (n > kMaxCounts) n = kMaxCounts;
    // n < 2^16 here, so this is a 32x16 multiply, not a full 32x32 one.
    uint16_t q = divide_saturated(kMradUsPerCount * static_cast<uint16_t>(n), dt_us);
    if (q > 32767u) q = 32767u;
    const int16_t s = static_cast<int16_t>(q);
    return negative ? static_cast<int16_t>(-s) : s;
  }

  // Keeps counts * kMradUsPerCount in 32 bits (~600 counts per tick at the reference
  // robot, > 10x any real wheel speed).
  static const uint32_t kMaxCounts = 0xFFFFFFFFUL / kMradUsPerCount;
  int32_t count_;
  uint32_t edge_us_;
  int16_t speed_;
};

}  // namespace mitotiani
