// Authenticated frames (protocol/README.md, "Authenticated frames"): the session key, the
// replay counter and the back-off after repeated failures. The schema marks which messages
// carry a MAC (their last field, `mac`); everything here is schema-independent.
//
//   session key  = SipHash-2-4(K, ctx || 0) || SipHash-2-4(K, ctx || 1),
//                  ctx = fingerprint u32 || robot id u8 || session nonce u32 (little-endian)
//   mac          = low 32 bits of SipHash-2-4(session key, counter u32 || id u8 || payload
//                  without mac)
//   counter      = 32 bits, strictly increasing in a session; the frame's seq byte is its
//                  low 8 bits, the robot supplies the rest: the one value in
//                  (last accepted, last accepted + 256] with those low bits.
// The per-frame MAC covers 9 bytes for a setpoint (two SipHash blocks) instead of 18: the
// constant part (fingerprint, robot id, session) is in the session key.
#pragma once
#include <stdint.h>

#include "protocol_runtime.h"
#include "hot_path.h"
#include "siphash.h"

namespace mitotiani {

class FrameAuth {
 public:
  enum class Verdict : uint8_t { kOk, kBadMac, kReplayed, kBackingOff };  // kBadMac: no session too

  // Consecutive refusals before the robot stops checking, and the first pause; each
  // further refusal doubles it up to kMaxBackoffMs, so a forger soon gets one try per 8 s:
  // ~2^31 tries (an even chance at a 32-bit tag) take ~545,000 years.
  static const uint8_t kFailuresBeforeBackoff = 4;
  static const uint16_t kFirstBackoffMs = 250;
  static const uint16_t kMaxBackoffMs = 8000;  // kFirstBackoffMs << 5
  static_assert(kFirstBackoffMs << 5 == kMaxBackoffMs, "five doublings reach the longest pause");

  // Power-up: no session, counters zero, no back-off.
  void reset() {
    has_session_ = false;
    bad_mac_ = replayed_ = 0;
    failures_ = 0;
  }

  // A new session (a hello with our fingerprint). The back-off is kept: a hello must not
  // buy a forger fresh tries.
  void start_session(const uint8_t* key, uint32_t fingerprint, uint8_t robot_id, uint32_t session) {
    uint8_t ctx[10];
    proto::detail::put32(ctx, fingerprint);
    ctx[4] = robot_id;
    proto::detail::put32(ctx + 5, session);
    ctx[9] = 0;
    siphash24(key, ctx, sizeof(ctx), session_key_);
    ctx[9] = 1;
    siphash24(key, ctx, sizeof(ctx), session_key_ + 8);
    last_counter_ = 0;
    has_session_ = true;
  }

  void end_session() { has_session_ = false; }

  // The verdict on an authenticated frame received at now_ms; counts refusals.
  Verdict check(const proto::Frame& f, uint32_t now_ms) {
    if (backing_off(now_ms)) return Verdict::kBackingOff;  // not even checked: no CPU for a forger
    if (!has_session_) return refuse(bad_mac_, Verdict::kBadMac, now_ms);
    uint32_t counter = (last_counter_ & 0xFFFFFF00UL) | f.seq;
    if (counter <= last_counter_) counter += 0x100;
    if (tag_matches(f, counter)) {
      last_counter_ = counter;
      failures_ = 0;
      return Verdict::kOk;
    }
    // Worth a second MAC only on this path: a frame signed for the counter 256 below is
    // one already used, i.e. a replay, not a forgery (below 256 it wraps: no match).
    if (tag_matches(f, counter - 0x100)) return refuse(replayed_, Verdict::kReplayed, now_ms);
    return refuse(bad_mac_, Verdict::kBadMac, now_ms);
  }

  bool backing_off(uint32_t now_ms) const {
    return in_backoff() && static_cast<int32_t>(backoff_until_ms_ - now_ms) > 0;
  }
  // Repeated refusals and no valid frame since: frames are checked only between pauses.
  bool in_backoff() const { return failures_ >= kFailuresBeforeBackoff; }
  // One byte each, saturating: telemetry (48 B) and a pong (15 B) must fit the AVR's
  // 63-byte transmit ring together.
  uint8_t bad_mac() const { return bad_mac_; }
  uint8_t replayed() const { return replayed_; }
  bool has_session() const { return has_session_; }
  // For the host-side twins in tests: the key the session's MACs are made with.
  void copy_session_key(uint8_t* out16) const {
    for (uint8_t i = 0; i < kSipKeySize; ++i) out16[i] = session_key_[i];
  }

  // The tag of a frame with this counter, id and payload (mac excluded): what the host
  // computes too. Public for the tests and the host-side twin.
  static uint32_t tag(const uint8_t* session_key, uint32_t counter, uint8_t id, const uint8_t* payload,
                      uint8_t n) {
    uint8_t msg[5 + proto::kMaxPayloadSize];
    proto::detail::put32(msg, counter);
    msg[4] = id;
    for (uint8_t i = 0; i < n; ++i) msg[5 + i] = payload[i];
    uint8_t t[8];
    siphash24(session_key, msg, 5u + n, t);
    return proto::detail::get32(t);
  }

 private:
  bool tag_matches(const proto::Frame& f, uint32_t counter) const {
    const uint8_t n = static_cast<uint8_t>(f.payload_size - 4);  // the mac is the last field
    return tag(session_key_, counter, f.id, f.payload, n) == proto::detail::get32(f.payload + n);
  }

  Verdict refuse(uint8_t& counter, Verdict v, uint32_t now_ms) {
    count(counter);
    if (failures_ < kFailuresBeforeBackoff + 5) ++failures_;  // 5 doublings reach the longest pause
    if (failures_ >= kFailuresBeforeBackoff) {
      backoff_until_ms_ = now_ms + (static_cast<uint16_t>(kFirstBackoffMs) << (failures_ - kFailuresBeforeBackoff));
    }
    return v;
  }

  static void count(uint8_t& n) {
    if (n != 0xFF) ++n;
  }

  uint8_t session_key_[kSipKeySize];
  uint32_t last_counter_;
  uint32_t backoff_until_ms_;
  uint8_t bad_mac_;
  uint8_t replayed_;
  uint8_t failures_;
  bool has_session_;
};

}  // namespace mitotiani
