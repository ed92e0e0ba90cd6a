// Battery millivolts from ADC counts: within 1 mV of the divider's exact formula for
// every count, for the reference divider and others.
#include <gtest/gtest.h>

#include "core/battery_divider.h"

using mitotiani::battery_mv_from_adc;
using mitotiani::battery_mv_per_count_q10;

namespace {
void expect_exact_within_1mv(uint32_t vref, uint32_t r_top, uint32_t r_bottom) {
  const uint32_t k = battery_mv_per_count_q10(vref, r_top, r_bottom);
  uint16_t previous = 0;
  for (uint16_t adc = 0; adc < 1024; ++adc) {
    const double exact = adc * static_cast<double>(vref) / 1024.0 * (r_top + r_bottom) / r_bottom;
    const uint16_t mv = battery_mv_from_adc(adc, k);
    EXPECT_NEAR(mv, exact, 1.0) << "adc " << adc;
    EXPECT_GE(mv, previous);
    previous = mv;
  }
}
}  // namespace

TEST(BatteryDivider, ReferenceDivider10kOver4k7AgainstAVcc) { expect_exact_within_1mv(5000, 10000, 4700); }

TEST(BatteryDivider, OtherDividersAndTheInternalReference) {
  expect_exact_within_1mv(1100, 10000, 1000);  // 1.1 V bandgap, 2S pack
  expect_exact_within_1mv(5000, 20000, 10000);  // 3S pack
  expect_exact_within_1mv(3300, 0, 1);          // no divider
}

TEST(BatteryDivider, AFull2SPackReadsItsVoltage) {
  // 8.4 V through 10k/4.7k is 2.686 V at the pin: 550 counts of 5 V / 1024.
  const uint32_t k = battery_mv_per_count_q10(5000, 10000, 4700);
  EXPECT_NEAR(battery_mv_from_adc(550, k), 8400, 16);  // one count is ~15.3 mV
}
