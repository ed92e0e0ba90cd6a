#include "eeprom.h"

#include <avr/eeprom.h>

namespace mitotiani {
namespace avr {

namespace {
// The image's .eeprom section: what simavr loads (the PIL) and `avrdude -U eeprom:w:...`
// would write from the ELF. The key is the test key 00 01 .. 0f that the host assumes for
// a robot without one; `mitotiani flash --key` replaces it on a real robot.
struct EepromImage {
  uint8_t robot_id;
  uint8_t reserved0;
  uint16_t boots;
  uint8_t reserved1[12];
  uint8_t key[16];
};
EEMEM EepromImage g_eeprom = {0xFF, 0xFF, 0xFFFF, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF},
                              {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15}};
static_assert(sizeof(EepromImage) == kEepromKey + 16, "layout of eeprom.h");
}  // namespace

uint8_t eeprom_robot_id(uint8_t fallback) {
  const uint8_t id = eeprom_read_byte(&g_eeprom.robot_id);
  return id == 0xFF ? fallback : id;
}

uint16_t eeprom_count_boot() {
  uint8_t b[2];  // read as a block: that routine is linked for the key already
  eeprom_read_block(b, &g_eeprom.boots, 2);
  const uint16_t boot = static_cast<uint16_t>((b[0] | (b[1] << 8)) + 1);  // erased 0xFFFF -> 0
  eeprom_update_byte(reinterpret_cast<uint8_t*>(&g_eeprom.boots), static_cast<uint8_t>(boot));
  eeprom_update_byte(reinterpret_cast<uint8_t*>(&g_eeprom.boots) + 1, static_cast<uint8_t>(boot >> 8));
  return boot;
}

void eeprom_key(uint8_t* out16) { eeprom_read_block(out16, g_eeprom.key, 16); }

}  // namespace avr
}  // namespace mitotiani
