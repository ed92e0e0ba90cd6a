// Unsigned 32/16 division for the speed estimate. avr-libc's generic 32/32 division
// costs ~600 cycles; this one produces the 16-bit quotient the estimator needs in 16
// shift-and-subtract steps (~200 cycles). Large divisors are first scaled into 15 bits
// together with the dividend (the relative precision lost is < 2^-15).
#pragma once
#include <stdint.h>

#include "hot_path.h"

namespace mitotiani {

// n / d, saturated at 0xFFFF; d > 0.
MT_HOT_INLINE uint16_t divide_saturated(uint32_t n, uint32_t d) {
  while (d > 0x7FFFu) {
    d >>= 1;
    n >>= 1;
  }
  const uint16_t d16 = static_cast<uint16_t>(d);
  if (d16 == 0) return 0xFFFF;
  if ((n >> 16) >= d16) return 0xFFFF;  // quotient would not fit in 16 bits
  // Restoring division: the high word holds the remainder, the low word collects the
  // quotient bits. The remainder stays below d < 2^15, so the shift never overflows.
#if defined(__AVR__)
  // The C loop below compiles to ~25 cycles per step on avr-gcc; this is ~12.
  uint8_t steps = 16;
  __asm__(
      "1:                \n\t"
      "lsl  %A0          \n\t"
      "rol  %B0          \n\t"
      "rol  %C0          \n\t"
      "rol  %D0          \n\t"
      "cp   %C0, %A2     \n\t"
      "cpc  %D0, %B2     \n\t"
      "brlo 2f           \n\t"
      "sub  %C0, %A2     \n\t"
      "sbc  %D0, %B2     \n\t"
      "ori  %A0, 1       \n\t"
      "2:                \n\t"
      "dec  %1           \n\t"
      "brne 1b           \n\t"
      : "+d"(n), "+r"(steps)
      : "r"(d16));
  return static_cast<uint16_t>(n);
#else
  uint32_t r = n;
  for (uint8_t i = 0; i < 16; ++i) {
    r <<= 1;
    if (static_cast<uint16_t>(r >> 16) >= d16) r = (r - (static_cast<uint32_t>(d16) << 16)) | 1u;
  }
  return static_cast<uint16_t>(r);
#endif
}

}  // namespace mitotiani
