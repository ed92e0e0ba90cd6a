// Reset cause, hardware watchdog and the painted stack.
#pragma once
#include <stdint.h>

namespace mitotiani {
namespace avr {

// Enables the hardware watchdog (250 ms): a hung main loop resets the MCU, and a reset
// leaves the motors off until a new handshake.
void watchdog_start();
inline void watchdog_kick() { __asm__ __volatile__("wdr"); }

bool reset_by_watchdog();
// Bytes between the end of static RAM and the deepest the stack has ever reached.
uint16_t stack_free();

}  // namespace avr
}  // namespace mitotiani
