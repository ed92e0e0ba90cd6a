// A constant multiplier in block floating point: value = mantissa * 2^-shift, with a
// 16-bit mantissa. Applying it is one 16x16->32 multiply and a shift, which the
// ATmega328P does in tens of cycles where a float multiply takes ~150. Gains are
// converted from float once, when a configuration is applied, never on the hot path.
#pragma once
#include <stdint.h>

namespace mitotiani {

class FixedGain {
 public:
  FixedGain() = default;

  // g >= 0. The largest shift keeping the mantissa in int16 gives ~15 bits of
  // precision; values beyond 32767 saturate (the config ranges keep them far below).
  static FixedGain from(float g) {
    FixedGain out;
    if (!(g > 0.0f)) return out;  // zero, negative or NaN: no gain
    if (g >= 32767.0f) {
      out.mantissa_ = 32767;
      return out;
    }
    uint8_t shift = 0;
    float scaled = g;
    while (shift < 30 && scaled * 2.0f < 32767.0f) {
      scaled *= 2.0f;
      ++shift;
    }
    out.mantissa_ = static_cast<int16_t>(scaled + 0.5f);
    out.shift_ = shift;
    return out;
  }

  // Rounded to nearest; an arithmetic right shift alone would bias negative inputs.
  int32_t apply(int16_t x) const {
    const int32_t product = static_cast<int32_t>(mantissa_) * x;
    if (shift_ == 0) return product;
    return (product + (static_cast<int32_t>(1) << (shift_ - 1))) >> shift_;
  }

  bool is_zero() const { return mantissa_ == 0; }
  int16_t mantissa() const { return mantissa_; }
  uint8_t shift() const { return shift_; }

 private:
  int16_t mantissa_ = 0;
  uint8_t shift_ = 0;
};

}  // namespace mitotiani
