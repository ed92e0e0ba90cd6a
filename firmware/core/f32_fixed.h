// Floats to fixed point without a float library. The config message carries the PID
// gains as IEEE-754 binary32; on the AVR, any float arithmetic would link ~1.2 KB of
// soft-float code into an 8 KB image, so the gains are converted from their bits with
// integer arithmetic: round(x * factor), rounded once, from the (nearly) exact product.
#pragma once
#include <stdint.h>

namespace mitotiani {

// The bits of a float and back (a copy, no arithmetic: folded for constants).
inline uint32_t f32_bits(float x) {
  uint32_t u;
  __builtin_memcpy(&u, &x, 4);
  return u;
}
inline float f32_from_bits(uint32_t u) {
  float x;
  __builtin_memcpy(&x, &u, 4);
  return x;
}

inline bool f32_is_finite(uint32_t bits) { return (bits & 0x7F800000UL) != 0x7F800000UL; }

// A positive constant factor as a 24-bit integer times a power of two:
// factor = mantissa * 2^-shift, mantissa in [2^23, 2^24). Build it with make_factor() in a
// constexpr context so the float arithmetic happens in the compiler only.
struct Factor {
  uint32_t mantissa;
  int8_t shift;
};

constexpr Factor make_factor(float f) {
  int8_t shift = 0;
  while (f >= 16777216.0f) {
    f *= 0.5f;
    --shift;
  }
  while (f < 8388608.0f) {
    f *= 2.0f;
    ++shift;
  }
  return Factor{static_cast<uint32_t>(f), shift};
}

// round(x * k) (half up) for the float x with these bits, saturated at max; 0 for
// negative numbers, NaN, zero and denormals (too small for any gain here).
// (The factor's parts are passed as scalars so that constant factors become immediates
// instead of RAM copies.)
inline uint32_t f32_scale(uint32_t bits, uint32_t k_mantissa, int8_t k_shift, uint32_t max) {
  const uint8_t exponent = static_cast<uint8_t>(bits >> 23);
  if ((bits & 0x80000000UL) || exponent == 0) return 0;
  if (exponent == 0xFF) return (bits & 0x7FFFFFUL) ? 0 : max;  // NaN : infinity
  const uint32_t m = (bits & 0x7FFFFFUL) | 0x800000UL;
  // v = m * k_mantissa / 2^16 (< 2^32) from three 24x8-bit products; the dropped
  // fraction is below 2 units of v, and v has at least 30 significant bits.
  const uint32_t v = m * static_cast<uint8_t>(k_mantissa >> 16) +
                     ((m * static_cast<uint8_t>(k_mantissa >> 8)) >> 8) +
                     ((m * static_cast<uint8_t>(k_mantissa)) >> 16);
  // x * k = v * 2^(exponent - 150 + 16 - k_shift)
  int16_t s = static_cast<int16_t>(exponent) - 134 - k_shift;
  if (s >= 0) {
    if (s >= 32 || v > (max >> s)) return max;
    return v << s;
  }
  s = static_cast<int16_t>(-s);
  if (s > 32) return 0;
  const uint32_t r = ((v >> (s - 1)) + 1) >> 1;
  return r > max ? max : r;
}

inline uint32_t f32_scale(uint32_t bits, Factor k, uint32_t max) {
  return f32_scale(bits, k.mantissa, k.shift, max);
}

}  // namespace mitotiani
