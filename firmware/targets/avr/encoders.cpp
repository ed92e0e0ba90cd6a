#include "encoders.h"

#include <avr/interrupt.h>
#include <avr/io.h>

#include "../../core/quadrature.h"
#include "board.h"
#include "clock.h"

namespace mitotiani {
namespace avr {
namespace {
// Shared with the interrupt handlers; main code reads them only inside cli()/SREG
// restore, whose memory clobbers keep the compiler from caching them.
QuadratureDecoder g_decoders[kWheels];

// Bit tests, not shifts: avr-gcc does variable-looking shifts of promoted ints bit by bit.
inline uint8_t left_ab(uint8_t pins) {
  return static_cast<uint8_t>(((pins & _BV(MT_ENC_LEFT_A)) ? 1u : 0u) | ((pins & _BV(MT_ENC_LEFT_B)) ? 2u : 0u));
}
inline uint8_t right_ab(uint8_t pins) {
  return static_cast<uint8_t>(((pins & _BV(MT_ENC_RIGHT_A)) ? 1u : 0u) | ((pins & _BV(MT_ENC_RIGHT_B)) ? 2u : 0u));
}
}  // namespace

void encoders_init() {
  const uint8_t mask = _BV(MT_ENC_LEFT_A) | _BV(MT_ENC_RIGHT_A) | _BV(MT_ENC_LEFT_B) | _BV(MT_ENC_RIGHT_B);
  DDRD &= static_cast<uint8_t>(~mask);
  PORTD |= mask;  // pull-ups: open-collector Hall sensors need them
  const uint8_t pins = PIND;
  const uint32_t now = clock_micros();
  g_decoders[kLeft].reset(left_ab(pins), now);
  g_decoders[kRight].reset(right_ab(pins), now);
  EICRA = _BV(ISC00) | _BV(ISC10);  // any logical change on INT0 and INT1
  EIMSK = _BV(INT0) | _BV(INT1);
  PCMSK2 = _BV(PCINT20) | _BV(PCINT21);
  PCICR |= _BV(PCIE2);
}

EncoderReading encoders_read(uint8_t wheel) {
  EncoderReading r;
  const uint8_t sreg = SREG;
  cli();
  const QuadratureDecoder& d = g_decoders[wheel];
  r.count = d.count();
  r.last_edge_us = d.last_edge_us();
  r.errors = d.errors();
  SREG = sreg;
  return r;
}

}  // namespace avr
}  // namespace mitotiani

using mitotiani::avr::g_decoders;

// All three vectors share one handler that feeds both decoders (the one whose levels
// did not change ignores the call): one copy of the code, and an edge on any pin is
// handled the same way. The clock is read inline, interrupts being already off.
// -O2: this runs on every edge (up to ~7,500 per second at full speed).
ISR(PCINT2_vect, __attribute__((optimize("O2")))) {
  const uint8_t pins = PIND;
  const auto now = [] { return mitotiani::avr::clock_micros_in_isr(); };
  g_decoders[mitotiani::kLeft].update_timed(mitotiani::avr::left_ab(pins), now);
  g_decoders[mitotiani::kRight].update_timed(mitotiani::avr::right_ab(pins), now);
}
ISR(INT0_vect, ISR_ALIASOF(PCINT2_vect));
ISR(INT1_vect, ISR_ALIASOF(PCINT2_vect));
