// Interrupt-driven USART0 with ring buffers. Neither side ever blocks: received bytes
// beyond the buffer are dropped (and flagged), and the firmware only writes a frame
// when write_space() says it fits.
#pragma once
#include <stdint.h>

namespace mitotiani {
namespace avr {

// Baud rate divisor with the U2X setting that gives the smaller error at F_CPU.
struct UartDivisor {
  uint16_t ubrr;
  bool u2x;
};
constexpr uint32_t uart_abs_diff(uint32_t a, uint32_t b) { return a > b ? a - b : b - a; }
constexpr uint32_t uart_actual(uint32_t f_cpu, uint16_t ubrr, uint32_t div) { return f_cpu / (div * (ubrr + 1UL)); }
constexpr uint16_t uart_ubrr(uint32_t f_cpu, uint32_t baud, uint32_t div) {
  return static_cast<uint16_t>((f_cpu + div * baud / 2) / (div * baud) - 1);
}
constexpr UartDivisor uart_divisor(uint32_t f_cpu, uint32_t baud) {
  return uart_abs_diff(uart_actual(f_cpu, uart_ubrr(f_cpu, baud, 16), 16), baud) <=
                 uart_abs_diff(uart_actual(f_cpu, uart_ubrr(f_cpu, baud, 8), 8), baud)
             ? UartDivisor{uart_ubrr(f_cpu, baud, 16), false}
             : UartDivisor{uart_ubrr(f_cpu, baud, 8), true};
}

void uart_init(UartDivisor divisor);
bool uart_read(uint8_t& byte);
uint16_t uart_write_space();
void uart_write(const uint8_t* data, uint16_t n);
bool uart_rx_overflowed();

}  // namespace avr
}  // namespace mitotiani
