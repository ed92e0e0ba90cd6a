// Microsecond clock on Timer0 (prescaler 64: 4 us per count, overflow every 1.024 ms).
// Timer1 is taken by the motor PWM and Timer2 stays free.
#pragma once
#include <stdint.h>

namespace mitotiani {
namespace avr {

void clock_init();
// Safe from main code and from interrupt handlers (keeps the interrupt state).
uint32_t clock_micros();

}  // namespace avr
}  // namespace mitotiani
