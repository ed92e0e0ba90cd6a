// Quadrature decoder for one wheel encoder (x4: every edge of both channels counts).
//
// Counting convention (the one Pololu uses for its micro-gearmotor encoders): the
// reference robot's "12 counts per motor revolution" are edges of BOTH channels, i.e.
// 3 pulses per channel per motor revolution, decoded x4. Through the 78.125:1 gearbox
// that is 12 * 78.125 = 937.5 counts per wheel revolution (2*pi/937.5 rad per count).
//
// Pin levels are packed as ab = A | (B << 1). Forward (positive count) is A leading B:
// 00 -> 01 -> 11 -> 10 -> 00. Wire the right motor so that ITS forward also reads as
// A leading B (swap its A/B wires, since it is mounted mirrored).
//
// Both channels changing between two updates is an illegal transition: the count is
// left alone (the direction is unknown) and an error is recorded. On the MCU this is
// called from the pin-change interrupts; it must stay short.
#pragma once
#include <stdint.h>

#include "hot_path.h"

namespace mitotiani {

class QuadratureDecoder {
 public:
  // Start from the current pin levels so that power-up is not counted as motion.
  void reset(uint8_t ab, uint32_t t_us) {
    position_ = gray_to_binary(ab);
    count_ = 0;
    last_edge_us_ = t_us;
    errors_ = 0;
  }

  // New pin levels at time t_us. Levels that did not change are ignored, so one
  // interrupt handler may feed both channels of both wheels.
  MT_HOT_INLINE void update(uint8_t ab, uint32_t t_us) {
    update_timed(ab, [t_us] { return t_us; });
  }

  // The same, with the time read by now() only for a counted edge: the interrupt
  // handler sees both wheels per edge and the clock read is most of its cost.
  template <class Now>
  MT_HOT_INLINE void update_timed(uint8_t ab, Now now) {
    const uint8_t position = gray_to_binary(ab);
    const uint8_t step = static_cast<uint8_t>((position - position_) & 3u);
    if (step == 0) return;
    position_ = position;
    if (step == 1) {
      ++count_;
    } else if (step == 3) {
      --count_;
    } else {  // step == 2: both channels moved, a missed edge or noise
      if (errors_ != 0xFF) ++errors_;
      return;  // an illegal transition is not an edge we can time
    }
    last_edge_us_ = now();
  }

  int32_t count() const { return count_; }
  uint32_t last_edge_us() const { return last_edge_us_; }
  uint8_t errors() const { return errors_; }  // saturating at 255

 private:
  // Gray code (A leading B) to a position 0..3 along the cycle.
  MT_HOT_INLINE static uint8_t gray_to_binary(uint8_t ab) {
    return static_cast<uint8_t>(ab ^ (ab >> 1));  // 00,01,11,10 -> 0,1,2,3
  }

  int32_t count_ = 0;
  uint32_t last_edge_us_ = 0;
  uint8_t position_ = 0;
  uint8_t errors_ = 0;
};

}  // namespace mitotiani
