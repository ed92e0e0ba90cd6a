// Both wheel encoders on interrupts: INT0/INT1 (A channels) and PCINT2 (B channels),
// handled in encoders_isr.S; the 16-bit edge fields are widened here at every read.
#pragma once
#include <stdint.h>

#include "../../hal/hal.h"

namespace mitotiani {
namespace avr {

void encoders_init();
// A consistent copy of one decoder's state (read with interrupts off).
EncoderReading encoders_read(uint8_t wheel);

}  // namespace avr
}  // namespace mitotiani
