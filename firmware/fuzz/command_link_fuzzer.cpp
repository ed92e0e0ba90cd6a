// libFuzzer target for the whole command link: arbitrary bytes go into the firmware's
// UART while simulated time runs, under ASan/UBSan. Properties checked on every pass:
//   - nothing crashes, reads out of bounds or overflows (the sanitizers);
//   - duties stay within +-full scale;
//   - a motor only runs if, since reset, a hello with our fingerprint and then a valid
//     setpoint arrived, with no stop or refused hello after it (an independent decoder
//     watching the same bytes is the oracle).
// Input layout: each byte goes to the UART; every 24 bytes simulated time advances by
// 1..16 ms taken from the byte, so frames, control ticks and watchdog timeouts interleave.
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "core/firmware.h"
#include "generated/mitotiani_protocol.h"
#include "targets/sil/sil_hal.h"

using namespace mitotiani;

namespace {

struct Oracle {
  proto::StreamDecoder decoder;
  bool handshake = false;
  bool may_move = false;

  void feed(uint8_t b) {
    if (decoder.feed(b) != proto::Verdict::kFrame) return;
    const proto::Frame& f = decoder.frame();
    proto::Hello hello;
    proto::Setpoint sp;
    if (proto::decode(f, &hello)) {
      handshake = hello.fingerprint == proto::kFingerprint;
      if (!handshake) may_move = false;
    } else if (proto::decode(f, &sp)) {
      if (handshake && proto::first_bad_field(sp) < 0) may_move = true;
    } else if (f.id == proto::Stop::kId) {
      may_move = false;
    }
  }
};

void check(Firmware<sil::SilHal>& fw, const Oracle& oracle) {
  for (uint8_t w = 0; w < kWheels; ++w) {
    const int16_t d = fw.hal().duty[w];
    if (d > kDutyFullScale || d < -kDutyFullScale) abort();
    if (d != 0 && !oracle.may_move) abort();
  }
  if ((fw.status() & proto::status::kMotorsEnabled) && !oracle.may_move) abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Firmware<sil::SilHal> fw;  // static: the sanitizers also see state reuse
  fw.hal().reset();
  fw.begin(1);
  Oracle oracle;
  for (size_t i = 0; i < size; ++i) {
    fw.hal().rx.push(data[i]);
    oracle.feed(data[i]);
    if (i % 24 == 23) fw.hal().now_us += 1000u * (1u + (data[i] & 0x0F));
    fw.poll();
    uint8_t b;
    while (fw.hal().tx.pop(b)) {
    }
    check(fw, oracle);
  }
  // Then silence: the watchdog must stop everything.
  for (int k = 0; k < 600; ++k) {
    fw.hal().now_us += 1000;
    fw.poll();
  }
  if (fw.hal().duty[kLeft] != 0 || fw.hal().duty[kRight] != 0) abort();
  return 0;
}
