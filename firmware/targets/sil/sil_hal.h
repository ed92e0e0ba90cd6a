// The HAL of the SIL target: simulated time, decoders fed with the simulator's edges,
// duties kept for mt_sil_outputs, byte queues for the UART.
#pragma once
#include <stdint.h>

#include "../../core/quadrature.h"
#include "../../hal/hal.h"

namespace mitotiani {
namespace sil {

template <uint16_t N>  // N a power of two
class ByteQueue {
 public:
  void clear() { head_ = tail_ = 0; }
  uint16_t size() const { return static_cast<uint16_t>(head_ - tail_); }
  uint16_t space() const { return static_cast<uint16_t>(N - size()); }
  bool push(uint8_t b) {
    if (space() == 0) return false;
    buf_[head_++ & (N - 1)] = b;
    return true;
  }
  bool pop(uint8_t& b) {
    if (size() == 0) return false;
    b = buf_[tail_++ & (N - 1)];
    return true;
  }

 private:
  uint8_t buf_[N];
  uint16_t head_ = 0, tail_ = 0;  // free-running, wrap together
};

class SilHal {
 public:
  // The simulator may queue a whole camera frame's worth of bytes before advancing.
  static const uint16_t kBytesPerPoll = 256;

  void reset() {
    now_us = 0;
    for (uint8_t w = 0; w < kWheels; ++w) {
      decoders[w].reset(0, 0);
      duty[w] = 0;
    }
    rx.clear();
    tx.clear();
    rx_overflow = false;
  }

  uint32_t micros() const { return now_us; }
  void encoders(EncoderReading* out) const {
    for (uint8_t w = 0; w < kWheels; ++w) {
      out[w] = EncoderReading{decoders[w].count(), decoders[w].last_edge_us(), decoders[w].errors()};
    }
  }
  void set_duty(uint8_t w, int16_t d) { duty[w] = d; }
  bool read_byte(uint8_t& b) { return rx.pop(b); }
  uint16_t write_space() const { return tx.space(); }
  void write(const uint8_t* data, uint16_t n) {
    for (uint16_t i = 0; i < n; ++i) tx.push(data[i]);
  }
  bool rx_overflowed() const { return rx_overflow; }
  bool reset_by_watchdog() const { return false; }
  void kick_watchdog() {}
  uint16_t stack_free() const { return 0; }  // not measurable on the host
  uint16_t battery_mv() const { return 0; }  // no battery in the simulator: "not measured"
  void read_key(uint8_t* out) const {
    for (uint8_t i = 0; i < 16; ++i) out[i] = key[i];
  }

  uint32_t now_us = 0;
  QuadratureDecoder decoders[kWheels];
  int16_t duty[kWheels] = {0, 0};
  ByteQueue<256> rx;
  ByteQueue<4096> tx;
  bool rx_overflow = false;
  uint8_t key[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};  // the test key (mt_sil_create)
};

}  // namespace sil
}  // namespace mitotiani
