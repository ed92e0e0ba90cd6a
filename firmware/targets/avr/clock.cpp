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
  uint32_t overflows = g_clock_overflows;
  const uint8_t count = TCNT0;
  // An overflow that happened after cli() is pending but not yet counted.
  if ((TIFR0 & _BV(TOV0)) && count < 255) ++overflows;
  SREG = sreg;
  return (overflows << 8) | count;
}

uint32_t clock_micros() { return clock_ticks() << kUsPerClockTickLog2; }

}  // namespace avr
}  // namespace mitotiani

ISR(TIMER0_OVF_vect) { mitotiani::avr::g_clock_overflows = mitotiani::avr::g_clock_overflows + 1; }
