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
// left alone (the direction is unknown) and an error is recorded.
//
// QuadratureEdges is the per-edge part. On the MCU its fields are a 16-bit count and a
// 16-bit time stamp (one 16-bit add, no 32-bit work per edge; the interrupt handlers in
// targets/avr/encoders_isr.S are update() in assembly over the same fields), and
// QuadratureWidener folds them into the 32-bit reading at every control tick. Host
// targets (SIL, tests) use QuadratureDecoder: update() itself, with 32-bit fields.
#pragma once
#include <stdint.h>

#include "hot_path.h"

namespace mitotiani {

// Gray code (A leading B) to a position 0..3 along the cycle.
MT_HOT_INLINE uint8_t quadrature_position(uint8_t ab) {
  return static_cast<uint8_t>(ab ^ (ab >> 1));  // 00,01,11,10 -> 0,1,2,3
}

template <class Count, class Stamp>
struct QuadratureEdges {
  Count count;      // x4 count (wraps at the width of Count)
  Stamp stamp;      // time of the latest counted edge, in the target's clock units
  uint8_t position; // quadrature_position() of the latest levels
  uint8_t errors;   // illegal transitions since reset, saturating at 255

  void reset(uint8_t ab, Stamp t) {
    count = 0;
    stamp = t;
    position = quadrature_position(ab);
    errors = 0;
  }
  // New pin levels; the clock is read by now() only for a counted edge. Levels that
  // did not change are ignored, so one handler may feed several decoders.
  template <class Now>
  MT_HOT_INLINE void update(uint8_t ab, Now now) {
    const uint8_t p = quadrature_position(ab);
    const uint8_t step = static_cast<uint8_t>((p - position) & 3u);
    if (step == 0) return;
    position = p;
    if (step == 2) {  // both channels moved: a missed edge or noise
      if (errors != 0xFF) ++errors;
      return;  // an illegal transition is not an edge we can time
    }
    if (step == 1) {
      ++count;
    } else {
      --count;
    }
    stamp = now();
  }
};

// A full-width decoder (host targets): count and time never need folding.
class QuadratureDecoder {
 public:
  // Start from the current pin levels so that power-up is not counted as motion.
  void reset(uint8_t ab, uint32_t t_us) { e_.reset(ab, t_us); }
  MT_HOT_INLINE void update(uint8_t ab, uint32_t t_us) {
    e_.update(ab, [t_us] { return t_us; });
  }
  int32_t count() const { return e_.count; }
  uint32_t last_edge_us() const { return e_.stamp; }
  uint8_t errors() const { return e_.errors; }  // saturating at 255

 private:
  QuadratureEdges<int32_t, uint32_t> e_{};
};

// Folds a QuadratureEdges<int16_t, uint16_t> (read consistently, e.g. with interrupts
// off) into a 32-bit count and a 32-bit edge time, given the 32-bit clock read after it.
// The low 16 bits of each are the edge fields last folded, so nothing else is kept.
// Exact if it is called at least once per 32,767 edges and within 65,536 clock units of
// every edge (the MCU calls it every 10 ms tick; 65,536 units of 4 us are 262 ms).
class QuadratureWidener {
 public:
  void reset(uint16_t stamp, uint32_t now) {
    count_ = 0;
    last_edge_ = now - static_cast<uint16_t>(static_cast<uint16_t>(now) - stamp);
  }

  void fold(const QuadratureEdges<int16_t, uint16_t>& e, uint32_t now) {
    const int16_t delta = static_cast<int16_t>(static_cast<uint16_t>(e.count) - static_cast<uint16_t>(count_));
    // A new edge moved the count or the stamp (a net-zero pair of edges moves the stamp);
    // it is then younger than the last fold, so the 16-bit age is its full age.
    if (delta != 0 || e.stamp != static_cast<uint16_t>(last_edge_)) {
      count_ += delta;
      last_edge_ = now - static_cast<uint16_t>(static_cast<uint16_t>(now) - e.stamp);
    }
  }

  int32_t count() const { return count_; }
  uint32_t last_edge() const { return last_edge_; }  // in the clock's units

 private:
  int32_t count_ = 0;
  uint32_t last_edge_ = 0;
};

}  // namespace mitotiani
