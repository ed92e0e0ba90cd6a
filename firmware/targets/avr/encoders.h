// Both wheel encoders on interrupts: INT0/INT1 (A channels) and PCINT2 (B channels),
// handled in encoders_isr.S; the 16-bit edge fields are widened here at every read.
#pragma once
#include <stdint.h>

#include "../../hal/hal.h"

namespace mitotiani {
namespace avr {

void encoders_init();
// Consistent copies of both decoders' states (read with interrupts off) into out[kWheels].
void encoders_read(EncoderReading* out);

}  // namespace avr
}  // namespace mitotiani
