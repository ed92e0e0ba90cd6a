// Battery voltage on the ADC through the divider of board.h, without waiting for the
// converter: each call returns the result of the conversion the previous call started.
#pragma once
#include <stdint.h>

namespace mitotiani {
namespace avr {

void battery_init();
// Millivolts at the pack from the latest finished conversion (0 before the first one:
// "not measured"), then starts the next. Called once per telemetry frame (every 50 ms at 20 Hz).
uint16_t battery_sample_mv();

}  // namespace avr
}  // namespace mitotiani
