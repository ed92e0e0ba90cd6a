// Microsecond clock on Timer0 (prescaler 64: 4 us per count, overflow every 1.024 ms).
// Timer1 is taken by the motor PWM and Timer2 stays free.
#pragma once
#include <avr/io.h>
#include <stdint.h>

namespace mitotiani {
namespace avr {

extern volatile uint32_t g_clock_overflows;

void clock_init();
// Safe from main code and from interrupt handlers (keeps the interrupt state).
uint32_t clock_micros();

// The same, inline, for interrupt handlers only (interrupts already disabled).
inline __attribute__((always_inline)) uint32_t clock_micros_in_isr() {
  uint32_t overflows = g_clock_overflows;
  const uint8_t count = TCNT0;
  // An overflow that happened after entering the handler is pending, not yet counted.
  if ((TIFR0 & _BV(TOV0)) && count < 255) ++overflows;
  return ((overflows << 8) | count) << 2;
}

}  // namespace avr
}  // namespace mitotiani
