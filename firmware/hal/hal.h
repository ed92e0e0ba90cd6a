// The hardware abstraction the firmware core runs on. The core is a template on a HAL
// type (static dispatch: no virtual calls on the hot path), so a target provides a
// class with exactly these members. Two exist: targets/avr (ATmega328P) and
// targets/sil (the host shared library that the simulator drives).
//
//   uint32_t micros();                      free-running microseconds since reset (wraps)
//   void encoders(EncoderReading* out);     both wheels' snapshots into out[kWheels],
//                                           consistent (ISR-safe on the MCU); one call
//                                           per control tick
//   void set_duty(uint8_t wheel, int16_t duty);  signed PWM duty, +-kDutyFullScale;
//                                           the sign drives the direction pin
//   bool read_byte(uint8_t& b);             one received UART byte, false when none
//   uint16_t write_space();                 free bytes in the transmit buffer
//   void write(const uint8_t* data, uint16_t n);  n <= write_space(), never blocks
//   bool rx_overflowed();                   the receive buffer dropped bytes since reset
//   bool reset_by_watchdog();               the last reset came from the MCU watchdog
//   void kick_watchdog();                   feed the MCU hardware watchdog
//   uint16_t stack_free();                  painted-stack high-water mark (0 if unknown)
//   uint16_t battery_mv();                  battery voltage, 0 = not measured; called once
//                                           per telemetry frame, must not block
//
// Wheels are indexed kLeft = 0, kRight = 1.
#pragma once
#include <stdint.h>

namespace mitotiani {

enum Wheel : uint8_t { kLeft = 0, kRight = 1, kWheels = 2 };

const int16_t kDutyFullScale = 10000;  // duty 1.0, the protocol's 1e-4 scale

struct EncoderReading {
  int32_t count;          // x4 quadrature count since reset
  uint32_t last_edge_us;  // time of the latest counted edge
  uint8_t errors;         // illegal transitions since reset (saturating)
};

}  // namespace mitotiani
