#include "encoders.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <stddef.h>

#include "../../core/quadrature.h"
#include "board.h"
#include "clock.h"
#include "encoder_layout.h"

using Edges = mitotiani::QuadratureEdges<int16_t, uint16_t>;

// Written by the interrupt handlers in encoders_isr.S (hence the C name and the layout
// checks); main code reads them only inside cli()/SREG restore, whose memory clobbers
// keep the compiler from caching them.
extern "C" {
Edges mt_encoder_edges[mitotiani::kWheels];
}
static_assert(offsetof(Edges, count) == MT_EDGES_COUNT, "encoder_layout.h: count");
static_assert(offsetof(Edges, stamp) == MT_EDGES_STAMP, "encoder_layout.h: stamp");
static_assert(offsetof(Edges, position) == MT_EDGES_POSITION, "encoder_layout.h: position");
static_assert(offsetof(Edges, errors) == MT_EDGES_ERRORS, "encoder_layout.h: errors");
static_assert(sizeof(Edges) == MT_EDGES_SIZE, "encoder_layout.h: size");

namespace mitotiani {
namespace avr {
namespace {
// Main-code only: the 32-bit readings the edges are folded into.
QuadratureWidener g_wideners[kWheels];

// Bit tests, not shifts: avr-gcc does variable-looking shifts of promoted ints bit by bit.
uint8_t left_ab(uint8_t pins) {
  return static_cast<uint8_t>(((pins & _BV(MT_ENC_LEFT_A)) ? 1u : 0u) | ((pins & _BV(MT_ENC_LEFT_B)) ? 2u : 0u));
}
uint8_t right_ab(uint8_t pins) {
  return static_cast<uint8_t>(((pins & _BV(MT_ENC_RIGHT_A)) ? 1u : 0u) | ((pins & _BV(MT_ENC_RIGHT_B)) ? 2u : 0u));
}
}  // namespace

void encoders_init() {
  const uint8_t mask = _BV(MT_ENC_LEFT_A) | _BV(MT_ENC_RIGHT_A) | _BV(MT_ENC_LEFT_B) | _BV(MT_ENC_RIGHT_B);
  DDRD &= static_cast<uint8_t>(~mask);
  PORTD |= mask;  // pull-ups: open-collector Hall sensors need them
  const uint8_t pins = PIND;
  const uint32_t now = clock_ticks();
  mt_encoder_edges[kLeft].reset(left_ab(pins), static_cast<uint16_t>(now));
  mt_encoder_edges[kRight].reset(right_ab(pins), static_cast<uint16_t>(now));
  for (uint8_t w = 0; w < kWheels; ++w) g_wideners[w].reset(static_cast<uint16_t>(now), now);
  EICRA = _BV(ISC00) | _BV(ISC10);  // any logical change on INT0 and INT1
  EIMSK = _BV(INT0) | _BV(INT1);
  PCMSK2 = _BV(PCINT20) | _BV(PCINT21);
  PCICR |= _BV(PCIE2);
}

namespace {
inline __attribute__((always_inline)) void widen(QuadratureWidener& w, const Edges& e, uint32_t now,
                                                 EncoderReading& r) {
  w.fold(e, now);
  r.count = w.count();
  r.last_edge_us = w.last_edge() << kUsPerClockTickLog2;
  r.errors = e.errors;
}
}  // namespace

// Both wheels at once, -O2: one interrupt-off window and one clock read per tick, and
// fixed addresses (the -Os per-wheel version cost the tick ~400 cycles more).
__attribute__((optimize("O2"))) void encoders_read(EncoderReading* out) {
  const uint8_t sreg = SREG;
  cli();
  const Edges left = mt_encoder_edges[kLeft];
  const Edges right = mt_encoder_edges[kRight];
  const uint32_t now = clock_ticks_interrupts_off();  // after the copies: no edge in them is younger
  SREG = sreg;
  widen(g_wideners[kLeft], left, now, out[kLeft]);
  widen(g_wideners[kRight], right, now, out[kRight]);
}

}  // namespace avr
}  // namespace mitotiani
