// The EEPROM: what makes one robot this robot. Layout (`mitotiani flash` writes it):
//   byte 0       robot id (0xFF, erased: the id built in)
//   bytes 2..3   boot count, little-endian: the high half of every session nonce
//   bytes 16..31 the 128-bit MAC key (erased: ff..ff, a key everyone knows)
#pragma once
#include <stdint.h>

namespace mitotiani {
namespace avr {

const uint8_t kEepromRobotId = 0;
const uint8_t kEepromBoots = 2;
const uint8_t kEepromKey = 16;

// The robot id, or fallback when byte 0 is erased.
uint8_t eeprom_robot_id(uint8_t fallback);
// Counts this boot in the EEPROM (one write per reset) and returns its number.
uint16_t eeprom_count_boot();
void eeprom_key(uint8_t* out16);

}  // namespace avr
}  // namespace mitotiani
