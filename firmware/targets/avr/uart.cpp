#include "uart.h"

#include <avr/interrupt.h>
#include <avr/io.h>

namespace mitotiani {
namespace avr {
namespace {
// Sizes are powers of two so that the index wrap is a mask. TX holds a telemetry frame
// (46 bytes on the wire) plus the longest reply (identity, 16 bytes) minus one; RX six
// setpoint frames (10 bytes each), ~17 ms of traffic at 38400 baud.
const uint8_t kRxSize = 64;
const uint8_t kTxSize = 64;
volatile uint8_t g_rx[kRxSize];
volatile uint8_t g_tx[kTxSize];
volatile uint8_t g_rx_head = 0, g_rx_tail = 0;  // head: written by the ISR
volatile uint8_t g_tx_head = 0, g_tx_tail = 0;  // tail: advanced by the ISR
volatile bool g_rx_overflow = false;
}  // namespace

void uart_init(UartDivisor divisor) {
  UBRR0 = divisor.ubrr;
  UCSR0A = divisor.u2x ? _BV(U2X0) : 0;
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);  // 8N1
  UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

bool uart_read(uint8_t& byte) {
  const uint8_t tail = g_rx_tail;
  if (tail == g_rx_head) return false;
  byte = g_rx[tail];
  g_rx_tail = static_cast<uint8_t>((tail + 1) & (kRxSize - 1));
  return true;
}

uint16_t uart_write_space() {
  return static_cast<uint8_t>((g_tx_tail - g_tx_head - 1) & (kTxSize - 1));
}

void uart_write(const uint8_t* data, uint16_t n) {
  uint8_t head = g_tx_head;
  for (uint16_t i = 0; i < n; ++i) {
    g_tx[head] = data[i];
    head = static_cast<uint8_t>((head + 1) & (kTxSize - 1));
  }
  g_tx_head = head;
  UCSR0B |= _BV(UDRIE0);  // the data-register-empty interrupt drains the buffer
}

bool uart_rx_overflowed() { return g_rx_overflow; }

}  // namespace avr
}  // namespace mitotiani

using namespace mitotiani::avr;

ISR(USART_RX_vect) {
  const uint8_t byte = UDR0;  // read first: it also clears the interrupt
  const uint8_t next = static_cast<uint8_t>((g_rx_head + 1) & (kRxSize - 1));
  if (next == g_rx_tail) {
    g_rx_overflow = true;
    return;
  }
  g_rx[g_rx_head] = byte;
  g_rx_head = next;
}

ISR(USART_UDRE_vect) {
  const uint8_t tail = g_tx_tail;
  if (tail == g_tx_head) {
    UCSR0B &= static_cast<uint8_t>(~_BV(UDRIE0));
    return;
  }
  UDR0 = g_tx[tail];
  g_tx_tail = static_cast<uint8_t>((tail + 1) & (kTxSize - 1));
}
