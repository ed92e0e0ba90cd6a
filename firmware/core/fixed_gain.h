// A constant multiplier in fixed point: value = mantissa / 2^kShift, the shift fixed at
// compile time and a multiple of 8: on the AVR a byte shift is register moves, while any
// other shift compiles (at -Os) to a loop of ~6 cycles per bit. Applying a gain is then
// one widening multiply, a rounding add and moves: ~30 cycles, where a float multiply
// takes ~150. Gains are converted from float bits once, when a configuration is applied,
// in integer arithmetic (f32_fixed.h: no float library on the MCU).
#pragma once
#include <stdint.h>

#include "f32_fixed.h"
#include "hot_path.h"

namespace mitotiani {

// Mantissa is int16_t (16x16->32 multiply) or int32_t for gains whose range needs it
// (32x16 multiply; the caller keeps mantissa * x within 32 bits).
template <uint8_t kShift, typename Mantissa = int16_t>
class FixedGain {
  static_assert(kShift % 8 == 0 && kShift <= 16, "byte-aligned shifts only (see above)");

 public:
  static constexpr float kScale = static_cast<float>(1UL << kShift);
  static constexpr uint32_t kMaxMantissa = sizeof(Mantissa) == 2 ? 32767UL : 2147483520UL;

  // The gain g * unit, g given by its float bits; to_mantissa = unit * 2^kShift (a
  // make_factor() constant). Large values saturate; zero, negative or NaN give zero.
  void set(uint32_t g_bits, Factor to_mantissa) {
    mantissa_ = static_cast<Mantissa>(f32_scale(g_bits, to_mantissa, kMaxMantissa));
  }

  // x * value, rounded to nearest (an arithmetic shift alone would bias negatives).
  MT_HOT_INLINE int32_t apply(int16_t x) const {
    const int32_t product = static_cast<int32_t>(mantissa_) * x;
    return kShift == 0 ? product : (product + kHalf) >> kShift;
  }

  bool is_zero() const { return mantissa_ == 0; }
  Mantissa mantissa() const { return mantissa_; }
  float value() const { return static_cast<float>(mantissa_) / kScale; }

 private:
  static constexpr int32_t kHalf = kShift == 0 ? 0 : (static_cast<int32_t>(1) << (kShift - 1));
  Mantissa mantissa_;
};

}  // namespace mitotiani
