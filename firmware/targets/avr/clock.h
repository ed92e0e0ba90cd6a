// Microsecond clock on Timer0 (prescaler 64: 4 us per count, overflow every 1.024 ms).
// Timer1 is taken by the motor PWM and Timer2 stays free.
#pragma once
#include <avr/io.h>
#include <stdint.h>

namespace mitotiani {
namespace avr {

constexpr uint8_t kUsPerClockTickLog2 = 2;  // 4 us per Timer0 count

// Timer0 overflows; the encoder interrupts (encoders_isr.S) read its low byte by this
// assembler name.
extern volatile uint32_t g_clock_overflows __asm__("mt_clock_overflows");

void clock_init();
// Timer0 counts since start (4 us each), 32 bits. Safe from main code and from
// interrupt handlers (keeps the interrupt state).
uint32_t clock_ticks();
uint32_t clock_micros();

// clock_ticks() with interrupts already off, inline (no call: its callers would save
// every call-used register around it).
inline __attribute__((always_inline)) uint32_t clock_ticks_interrupts_off() {
  uint32_t overflows = g_clock_overflows;
  const uint8_t count = TCNT0;
  // An overflow that happened after interrupts went off is pending, not yet counted.
  if ((TIFR0 & _BV(TOV0)) && count < 255) ++overflows;
  return (overflows << 8) | count;
}

}  // namespace avr
}  // namespace mitotiani
