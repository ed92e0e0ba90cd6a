// The byte side of the command link: received bytes go through the generated stream
// decoder (COBS, CRC, version, id and length checks), every rejected frame is counted by
// reason, and replies are encoded into one scratch buffer and written only if the whole
// frame fits in the transmit buffer (a frame is never half-sent; drops are counted).
#pragma once
#include <stdint.h>

#include "../generated/mitotiani_protocol.h"

namespace mitotiani {

class CommandLink {
 public:
  // Number of reject reasons, Verdict::kBadCobs (1) .. Verdict::kBadVersion (5).
  static const uint8_t kReasons = 5;

  void reset() {
    decoder_.reset();
    for (uint8_t i = 0; i < kReasons; ++i) rejected_[i] = 0;
    frames_ok_ = 0;
    tx_dropped_ = 0;
    seq_ = 0;
  }

  // One received byte; returns the frame it completed, or nullptr.
  const proto::Frame* feed(uint8_t byte) {
    const proto::Verdict v = decoder_.feed(byte);
    if (v == proto::Verdict::kNone) return nullptr;
    if (v == proto::Verdict::kFrame) {
      if (frames_ok_ != 0xFFFF) ++frames_ok_;
      return &decoder_.frame();
    }
    uint16_t& n = rejected_[static_cast<uint8_t>(v) - 1];
    if (n != 0xFFFF) ++n;
    return nullptr;
  }

  uint16_t rejected(proto::Verdict reason) const {
    const uint8_t i = static_cast<uint8_t>(reason);
    return (i >= 1 && i <= kReasons) ? rejected_[i - 1] : 0;
  }
  uint16_t frames_ok() const { return frames_ok_; }
  uint16_t tx_dropped() const { return tx_dropped_; }

  // Encode msg and hand it to the HAL if it fits; false (counted) when it does not.
  template <class Hal, class Msg>
  bool send(Hal& hal, const Msg& msg) {
    return transmit(hal, proto::encode(msg, seq_, tx_, sizeof(tx_)));
  }

 private:
  // The encoded frame (n bytes in tx_, 0 if it could not be encoded) to the HAL: one copy
  // of this for every message type.
  template <class Hal>
  __attribute__((noinline)) bool transmit(Hal& hal, size_t n) {
    if (n == 0 || hal.write_space() < n) {
      if (tx_dropped_ != 0xFFFF) ++tx_dropped_;
      return false;
    }
    hal.write(tx_, static_cast<uint16_t>(n));
    ++seq_;
    return true;
  }

  proto::StreamDecoder decoder_;
  uint8_t tx_[proto::kMaxWireSize];
  uint16_t rejected_[kReasons];
  uint16_t frames_ok_;
  uint16_t tx_dropped_;
  uint8_t seq_;
};

}  // namespace mitotiani
