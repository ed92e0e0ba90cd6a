// Test rig: the whole firmware on the SIL HAL, a main loop stepping simulated time, and
// helpers to send host frames and collect the robot's replies. Like an honest host, the rig
// signs authenticated messages with the robot's key for the session its last identity
// reply announced (send_unsigned() does not).
#pragma once
#include <math.h>
#include <stdint.h>

#include <vector>

#include "core/firmware.h"
#include "generated/mitotiani_protocol.h"
#include "targets/sil/sil_hal.h"

namespace mitotiani {
namespace testing {

struct Reply {
  uint8_t id;
  uint8_t seq;
  std::vector<uint8_t> payload;
  template <class M>
  bool as(M* m) const {
    proto::Frame f{0, id, seq, static_cast<uint8_t>(payload.size()), payload.data()};
    return proto::decode(f, m);
  }
};

class FirmwareRig {
 public:
  explicit FirmwareRig(uint8_t robot_id = 7, uint32_t baud = 38400) {
    fw.hal().reset();
    fw.begin(robot_id, baud);
  }

  // The main loop, one pass every 200 us of simulated time.
  void run_for(uint32_t us) {
    const uint32_t end = hal().now_us + us;
    while (static_cast<int32_t>(end - hal().now_us) > 0) {
      hal().now_us += 200;
      fw.poll();
      collect();
    }
  }

  template <class M>
  void send(const M& m, uint8_t seq = 0) {
    send_unsigned(sign(m, seq), seq);
  }

  template <class M>
  void send_unsigned(const M& m, uint8_t seq = 0) {
    uint8_t buf[proto::kMaxWireSize];
    const size_t n = proto::encode(m, seq, buf, sizeof(buf));
    ASSERT_GT(n, 0u) << "test frame does not encode";
    bytes(buf, n);
  }

  // m with the MAC the robot expects next for this seq (m itself when not authenticated).
  template <class M>
  M sign(M m, uint8_t seq) {
    if (!proto::Schema::authenticated(M::kId)) return m;
    const uint32_t counter = next_counter(seq);
    uint8_t buf[proto::kMaxWireSize];
    const size_t n = proto::encode(m, seq, buf, sizeof(buf));
    proto::Frame f;
    if (n == 0 || proto::decode_frame_in_place(buf, n - 1, &f) != proto::Verdict::kFrame) return m;
    mac_of(&m, FrameAuth::tag(session_key, counter, M::kId, f.payload, static_cast<uint8_t>(f.payload_size - 4)));
    return m;
  }

  void bytes(const uint8_t* p, size_t n) {
    for (size_t i = 0; i < n; ++i) ASSERT_TRUE(hal().rx.push(p[i]));
  }

  // A frame built by hand (to send what a correct encoder never would): header, payload,
  // CRC (corrupted on request), COBS, delimiter.
  void raw_frame(uint8_t version, uint8_t id, const uint8_t* payload, size_t n, bool bad_crc = false) {
    uint8_t raw[64], wire[80];
    raw[0] = static_cast<uint8_t>(version << 4);
    raw[1] = id;
    raw[2] = 0;
    for (size_t i = 0; i < n; ++i) raw[3 + i] = payload[i];
    const uint16_t crc = static_cast<uint16_t>(proto::crc16(raw, 3 + n) ^ (bad_crc ? 0x0100 : 0));
    raw[3 + n] = static_cast<uint8_t>(crc);
    raw[4 + n] = static_cast<uint8_t>(crc >> 8);
    const size_t m = proto::cobs_encode(raw, n + 5, wire, sizeof(wire) - 1);
    ASSERT_GT(m, 0u);
    wire[m] = 0;
    bytes(wire, m + 1);
  }

  void handshake() {
    send(proto::Hello{proto::kFingerprint});
    run_for(1000);
  }

  // Replies of one message type received so far (and forget them).
  template <class M>
  std::vector<M> take() {
    std::vector<M> out;
    std::vector<Reply> rest;
    for (const Reply& r : replies) {
      M m;
      if (r.as(&m)) out.push_back(m); else rest.push_back(r);
    }
    replies.swap(rest);
    return out;
  }

  // Writes the MAC into the last 4 bytes of a hand-made authenticated payload.
  void sign_payload(uint8_t id, uint8_t seq, uint8_t* p, size_t n) {
    const uint32_t tag = FrameAuth::tag(session_key, next_counter(seq), id, p, static_cast<uint8_t>(n - 4));
    for (uint8_t i = 0; i < 4; ++i) p[n - 4 + i] = static_cast<uint8_t>(tag >> (8 * i));
  }

  // The counter the robot reconstructs from seq: the next after the last one used.
  uint32_t next_counter(uint8_t seq) {
    uint32_t counter = (counter_ & 0xFFFFFF00UL) | seq;
    if (counter <= counter_) counter += 0x100;
    counter_ = counter;
    return counter;
  }

  // The session key the robot derives from hello (frame_auth.h), from this identity.
  void start_session(const proto::Identity& id) {
    uint8_t key[16];
    hal().read_key(key);
    FrameAuth robot_side;
    robot_side.reset();
    robot_side.start_session(key, proto::kFingerprint, id.robot_id, id.session);
    robot_side.copy_session_key(session_key);
    counter_ = 0;
  }

  sil::SilHal& hal() { return fw.hal(); }
  int16_t duty(uint8_t w) { return hal().duty[w]; }

  Firmware<sil::SilHal> fw{};
  std::vector<Reply> replies;
  uint8_t session_key[16] = {};

 private:
  static void mac_of(proto::Setpoint* m, uint32_t tag) { m->mac = tag; }
  static void mac_of(proto::Config* m, uint32_t tag) { m->mac = tag; }
  template <class M>
  static void mac_of(M*, uint32_t) {}

  void collect() {
    uint8_t b;
    while (hal().tx.pop(b)) {
      if (decoder_.feed(b) == proto::Verdict::kFrame) {
        const proto::Frame& f = decoder_.frame();
        replies.push_back(Reply{f.id, f.seq, std::vector<uint8_t>(f.payload, f.payload + f.payload_size)});
        proto::Identity id;
        if (proto::decode(f, &id) && id.accepted) start_session(id);
      }
    }
  }
  proto::StreamDecoder decoder_;
  uint32_t counter_ = 0;
};

inline proto::Config default_config() {
  proto::Config c;
  c.kp = defaults::kKp;
  c.ki = defaults::kKi;
  c.kd = defaults::kKd;
  c.kff = defaults::kKff;
  c.max_wheel_speed = defaults::kMaxWheelSpeedRadS;
  c.max_wheel_accel = defaults::kMaxWheelAccelRadS2;
  c.watchdog_ms = defaults::kWatchdogMs;
  c.telemetry_hz = defaults::kTelemetryHz;
  return c;
}

}  // namespace testing
}  // namespace mitotiani
