// ATmega328P entry point: bring up the drivers, then run the firmware's main loop and
// feed the hardware watchdog once per pass.
//
// Bare metal on avr-libc, no Arduino framework: the whole image must fit 8 KB of flash
// and 512 B of static RAM, and the firmware needs Timer0/Timer1, both external
// interrupts and the UART interrupts to itself (Arduino's core claims Timer0 and the
// UART ISRs and adds ~1 KB of code and ~150 B of RAM we would not use).
#include <avr/interrupt.h>

#include "../../core/firmware.h"
#include "../../core/robot_defaults.h"
#include "avr_hal.h"

#ifndef MT_BAUD
#define MT_BAUD mitotiani::defaults::kBaud
#endif
#ifndef MT_ROBOT_ID
#define MT_ROBOT_ID 0
#endif

using namespace mitotiani;

namespace {
Firmware<avr::AvrHal> g_firmware;  // zero-initialised .bss; begin() sets it up
}  // namespace

int main() {
  avr::motors_init();  // outputs off first: nothing moves during the rest of the start-up
  avr::clock_init();
  avr::uart_init(avr::uart_divisor(F_CPU, MT_BAUD));
  sei();  // the encoders read the clock at init
  avr::encoders_init();
  avr::battery_init();
  // EEPROM byte 0 holds the robot id (avrdude -U eeprom:w:3:m sets robot 3); an erased
  // EEPROM (0xFF) falls back to the id given at build time. eeprom.h has the rest.
  g_firmware.begin(avr::eeprom_robot_id(MT_ROBOT_ID), MT_BAUD, avr::eeprom_count_boot());
  avr::watchdog_start();
  for (;;) {
    g_firmware.poll();
    g_firmware.hal().kick_watchdog();
  }
}
