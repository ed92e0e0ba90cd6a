#include "system.h"

#include <avr/io.h>
#include <avr/wdt.h>

extern uint8_t _end;         // first byte after .data/.bss/.noinit (linker symbol)

namespace {
const uint8_t kPaint = 0xC5;
// Filled before the C runtime clears .bss, so it must live in .noinit.
uint8_t g_reset_flags __attribute__((section(".noinit")));
uint8_t* g_lowest_used __attribute__((section(".noinit")));
}  // namespace

// Runs before anything touches the stack. Optiboot clears MCUSR and hands the flags
// over in r2; without a bootloader MCUSR still holds them. The watchdog must be turned
// off here: after a watchdog reset it stays armed with its shortest timeout.
extern "C" void mt_early_init(void) __attribute__((naked, used, section(".init3")));
extern "C" void mt_early_init(void) {
  uint8_t r2;
  __asm__ __volatile__("mov %0, r2" : "=r"(r2));
  const uint8_t mcusr = MCUSR;
  g_reset_flags = mcusr != 0 ? mcusr : r2;
  MCUSR = 0;
  wdt_disable();
  // Paint the free RAM between the end of static data and the current stack pointer.
  for (uint8_t* p = &_end; p < reinterpret_cast<uint8_t*>(SP); ++p) *p = kPaint;
  g_lowest_used = reinterpret_cast<uint8_t*>(SP);
}

namespace mitotiani {
namespace avr {

void watchdog_start() { wdt_enable(WDTO_250MS); }

bool reset_by_watchdog() { return (g_reset_flags & _BV(WDRF)) != 0; }

// The painted region only shrinks, so each call resumes from the last boundary and
// walks down until four painted bytes in a row (a single 0xC5 pushed on the stack
// must not end the walk): usually a handful of compares, not a scan of all free RAM.
uint16_t stack_free() {
  uint8_t* p = g_lowest_used;
  while (p - 4 >= &_end &&
         !(p[-1] == kPaint && p[-2] == kPaint && p[-3] == kPaint && p[-4] == kPaint)) {
    --p;
  }
  g_lowest_used = p;
  return static_cast<uint16_t>(p - &_end);
}

}  // namespace avr
}  // namespace mitotiani
