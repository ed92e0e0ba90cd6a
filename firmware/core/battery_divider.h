// Battery millivolts from an ADC count through a resistor divider: pack -- Rtop -- ADC
// pin -- Rbottom -- GND, 10-bit ADC against vref_mv. Integer only (no float library on
// the MCU): one 16x32 multiply by the mV per count as a multiple of 2^-10.
#pragma once
#include <stdint.h>

namespace mitotiani {

constexpr uint32_t battery_mv_per_count_q10(uint32_t vref_mv, uint32_t r_top_ohm, uint32_t r_bottom_ohm) {
  return (vref_mv * (r_top_ohm + r_bottom_ohm) + r_bottom_ohm / 2) / r_bottom_ohm;
}

inline uint16_t battery_mv_from_adc(uint16_t adc, uint32_t mv_per_count_q10) {
  return static_cast<uint16_t>((adc * mv_per_count_q10 + 512u) >> 10);  // rounded
}

}  // namespace mitotiani
