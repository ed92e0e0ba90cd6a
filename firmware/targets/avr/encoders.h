// Both wheel encoders on interrupts: INT0/INT1 (A channels) and PCINT2 (B channels).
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
