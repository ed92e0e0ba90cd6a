// Firmware version, reported in the identity reply.
#pragma once
#include <stdint.h>

namespace mitotiani {
const uint8_t kFirmwareMajor = 0;
const uint8_t kFirmwareMinor = 1;
const uint8_t kFirmwarePatch = 0;
}  // namespace mitotiani
