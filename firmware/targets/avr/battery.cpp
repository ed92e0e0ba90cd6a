#include "battery.h"

#include <avr/io.h>

#include "../../core/battery_divider.h"
#include "board.h"

namespace mitotiani {
namespace avr {
namespace {
constexpr uint32_t kMvPerCountQ10 =
    battery_mv_per_count_q10(MT_BATTERY_VREF_MV, MT_BATTERY_R_TOP_OHM, MT_BATTERY_R_BOTTOM_OHM);
static_assert(kMvPerCountQ10 * 1023u >> 10 <= 0xFFFFu, "the divider's full scale must fit in u16 mV");
}  // namespace

void battery_init() {
  ADMUX = _BV(REFS0) | MT_BATTERY_ADC;  // AVcc reference, the battery channel
  ADCSRA = _BV(ADEN) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);  // 125 kHz: ~104 us per conversion
}

uint16_t battery_sample_mv() {
  // ADC holds the latest finished conversion: frames come milliseconds apart and one
  // conversion takes ~104 us, so it is the one started last time (before the first one
  // ADC reads 0, i.e. "not measured").
  const uint16_t mv = battery_mv_from_adc(ADC, kMvPerCountQ10);
  ADCSRA |= _BV(ADSC);
  return mv;
}

}  // namespace avr
}  // namespace mitotiani
