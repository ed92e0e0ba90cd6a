// Two H-bridge channels: Timer1 phase-correct PWM at 20 kHz (inaudible, and slow enough
// for common drivers) on OC1A/OC1B, one direction pin per motor.
#pragma once
#include <stdint.h>

namespace mitotiani {
namespace avr {

void motors_init();  // both outputs off
// duty in +-kDutyFullScale (1e-4 steps); the sign sets the direction pin.
void motors_set(uint8_t wheel, int16_t duty);

}  // namespace avr
}  // namespace mitotiani
