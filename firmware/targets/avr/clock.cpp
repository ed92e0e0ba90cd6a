#include "clock.h"

#include <avr/interrupt.h>
#include <avr/io.h>

namespace mitotiani {
namespace avr {
volatile uint32_t g_clock_overflows = 0;

void clock_init() {
  TCCR0A = 0;
  TCCR0B = _BV(CS01) | _BV(CS00);  // clk/64
  TIMSK0 = _BV(TOIE0);
}

uint32_t clock_ticks() {
  const uint8_t sreg = SREG;
  cli();
  const uint32_t ticks = clock_ticks_interrupts_off();
  SREG = sreg;
  return ticks;
}

uint32_t clock_micros() { return clock_ticks() << kUsPerClockTickLog2; }

}  // namespace avr
}  // namespace mitotiani

// TIMER0_OVF_vect is in clock_isr.S.
