// Validation of a run-time configuration message. A config is applied only if every
// field is valid; otherwise the reply names the first bad field and why, and the old
// configuration stays. Field indices are the schema's (0 = kp ... 7 = telemetry_hz).
#pragma once
#include <stdint.h>

#include "../generated/mitotiani_protocol.h"
#include "f32_fixed.h"

namespace mitotiani {

struct ConfigVerdict {
  proto::ConfigResult result;
  uint8_t field_index;  // 255 when accepted
};

const uint8_t kConfigTelemetryHzField = 7;
const uint8_t kNoField = 255;

// baud: the UART rate; telemetry may use at most 80 % of the robot-to-host direction,
// leaving room for identity, pong and config replies. The raw message: gains as float
// bits, checked without float arithmetic.
inline ConfigVerdict check_config(const proto::raw::Config& c, uint32_t baud) {
  const uint32_t gains[4] = {c.kp, c.ki, c.kd, c.kff};
  for (uint8_t i = 0; i < 4; ++i) {
    if (!f32_is_finite(gains[i])) return {proto::ConfigResult::kNotFinite, i};
  }
  const int bad = proto::first_bad_field(c);
  if (bad >= 0) return {proto::ConfigResult::kOutOfRange, static_cast<uint8_t>(bad)};
  // 10 bits per byte on the wire (8N1).
  const uint32_t telemetry_bits_per_s =
      static_cast<uint32_t>(proto::Telemetry::kPayloadSize + 7u) * 10u * c.telemetry_hz;
  if (telemetry_bits_per_s * 5u > baud * 4u) {
    return {proto::ConfigResult::kInconsistent, kConfigTelemetryHzField};
  }
  return {proto::ConfigResult::kAccepted, kNoField};
}

}  // namespace mitotiani
