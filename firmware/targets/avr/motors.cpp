#include "motors.h"

#include <avr/io.h>

#include "../../hal/hal.h"
#include "board.h"

namespace mitotiani {
namespace avr {
namespace {
// Phase-correct PWM counts up to TOP and back: f = F_CPU / (2 * TOP) = 20 kHz.
const uint16_t kTop = static_cast<uint16_t>(F_CPU / (2UL * 20000UL));
// duty -> compare as a multiply and a shift (a 32-bit division costs ~600 cycles here).
const uint32_t kScaleQ16 = (static_cast<uint32_t>(kTop) * 65536UL + kDutyFullScale - 1) / kDutyFullScale;
}

void motors_init() {
  DDRB |= _BV(MT_PWM_LEFT) | _BV(MT_PWM_RIGHT) | _BV(MT_DIR_RIGHT);
  DDRD |= _BV(MT_DIR_LEFT);
  OCR1A = 0;
  OCR1B = 0;
  ICR1 = kTop;
  // Mode 10: phase-correct PWM, TOP = ICR1; non-inverting on both outputs; clk/1.
  TCCR1A = _BV(COM1A1) | _BV(COM1B1) | _BV(WGM11);
  TCCR1B = _BV(WGM13) | _BV(CS10);
}

void motors_set(uint8_t wheel, int16_t duty) {
  const bool reverse = duty < 0;
  uint16_t magnitude = static_cast<uint16_t>(reverse ? -duty : duty);
  if (magnitude > static_cast<uint16_t>(kDutyFullScale)) magnitude = kDutyFullScale;
  uint16_t compare = static_cast<uint16_t>((magnitude * kScaleQ16) >> 16);
  if (compare > kTop) compare = kTop;
  if (wheel == kLeft) {
    if (reverse) PORTD |= _BV(MT_DIR_LEFT); else PORTD &= static_cast<uint8_t>(~_BV(MT_DIR_LEFT));
    OCR1A = compare;
  } else {
    if (reverse) PORTB |= _BV(MT_DIR_RIGHT); else PORTB &= static_cast<uint8_t>(~_BV(MT_DIR_RIGHT));
    OCR1B = compare;
  }
}

}  // namespace avr
}  // namespace mitotiani
