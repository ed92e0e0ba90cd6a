// What the firmware needs from the generated header, built for the ATmega328P: the stream
// decoder, decode() of every host-to-robot message and encode() of every robot-to-host one,
// through the raw:: (integer) messages as the firmware uses them, so no float library.
// The tests build it with avr-g++ -std=gnu++14 -Os -Wall -Wextra -Werror;
// benchmarks/protocol_wire_size.py reports its flash and RAM (avr-size).
#include "mitotiani_protocol.h"

using namespace mitotiani::proto;
namespace r = mitotiani::proto::raw;

static StreamDecoder decoder;
volatile uint8_t uart_rx;  // stand-ins for the UART data registers
volatile uint8_t uart_tx;
volatile uint32_t sink;
static uint8_t tx_frame[kMaxWireSize];

template <class M>
static void send(const M& m, uint8_t seq) {
  const size_t n = encode(m, seq, tx_frame, sizeof tx_frame);
  for (size_t i = 0; i < n; ++i) uart_tx = tx_frame[i];
}

int main() {
  uint8_t seq = 0;
  for (;;) {
    if (decoder.feed(uart_rx) != Verdict::kFrame) continue;
    const Frame& f = decoder.frame();
    r::Hello hello;
    r::Setpoint setpoint;
    r::Config config;
    r::Ping ping;
    r::Stop stop;
    if (decode(f, &hello)) {
      r::Identity id{};
      id.fingerprint = kFingerprint;
      id.accepted = hello.fingerprint == kFingerprint;
      send(id, seq++);
    } else if (decode(f, &setpoint)) {
      r::Telemetry t{};
      t.speed_left = setpoint.left;
      t.speed_right = setpoint.right;
      t.last_setpoint_seq = f.seq;
      send(t, seq++);
    } else if (decode(f, &config)) {
      r::ConfigReply reply{};
      const int bad = first_bad_field(config);
      reply.result = bad < 0 ? ConfigResult::kAccepted : ConfigResult::kOutOfRange;
      reply.field_index = static_cast<uint8_t>(bad < 0 ? 255 : bad);
      sink = config.kp;
      send(reply, seq++);
    } else if (decode(f, &ping)) {
      r::Pong p{};
      p.token = ping.token;
      send(p, seq++);
    } else if (decode(f, &stop)) {
      sink = 0;
    }
  }
}
