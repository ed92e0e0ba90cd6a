// The HAL of the ATmega328P target: thin inline forwards to the drivers in this folder.
#pragma once
#include <stdint.h>

#include "../../hal/hal.h"
#include "battery.h"
#include "clock.h"
#include "eeprom.h"
#include "encoders.h"
#include "motors.h"
#include "system.h"
#include "uart.h"

namespace mitotiani {
namespace avr {

class AvrHal {
 public:
  // A setpoint frame is 10 bytes: 32 bytes per pass keeps up with 38400 baud (3.8 bytes
  // per ms) while bounding the time between control-tick checks.
  static const uint16_t kBytesPerPoll = 32;

  uint32_t micros() { return clock_micros(); }
  void encoders(EncoderReading* out) { encoders_read(out); }
  void set_duty(uint8_t wheel, int16_t duty) { motors_set(wheel, duty); }
  bool read_byte(uint8_t& b) { return uart_read(b); }
  uint16_t write_space() { return uart_write_space(); }
  void write(const uint8_t* data, uint16_t n) { uart_write(data, n); }
  bool rx_overflowed() const { return uart_rx_overflowed(); }
  bool reset_by_watchdog() const { return avr::reset_by_watchdog(); }
  void kick_watchdog() { watchdog_kick(); }
  uint16_t stack_free() { return avr::stack_free(); }
  uint16_t battery_mv() { return battery_sample_mv(); }
  void read_key(uint8_t* out) { eeprom_key(out); }
};

}  // namespace avr
}  // namespace mitotiani
