// decode_stream: read a byte stream on stdin, print one line per verdict of the generated
// StreamDecoder. A small tool for captures (`decode_stream < capture.bin`) and the C++ side of
// the differential test against the Python decoder (tests/protocol/test_differential.py).
//   FRAME <id> <seq> <flags> <payload hex> <field>=<value> ...
//   REJECT <reason>
#include <stdio.h>

#include "mitotiani_protocol.h"

namespace {

using namespace mitotiani::proto;

const char* reason_name(Verdict v) {
  switch (v) {
    case Verdict::kBadCobs: return "BAD_COBS";
    case Verdict::kBadLength: return "BAD_LENGTH";
    case Verdict::kBadCrc: return "BAD_CRC";
    case Verdict::kUnknownId: return "UNKNOWN_ID";
    case Verdict::kBadVersion: return "BAD_VERSION";
    default: return "?";
  }
}

void print_value(const char* name, double v) { printf(" %s=%.9g", name, v); }

#include "print_fields.inc"

}  // namespace

int main() {
  StreamDecoder decoder;
  int c;
  while ((c = getchar()) != EOF) {
    const Verdict v = decoder.feed(static_cast<uint8_t>(c));
    if (v == Verdict::kNone) continue;
    if (v != Verdict::kFrame) {
      printf("REJECT %s\n", reason_name(v));
      continue;
    }
    const Frame& f = decoder.frame();
    printf("FRAME %u %u %u ", f.id, f.seq, f.flags);
    for (uint8_t i = 0; i < f.payload_size; ++i) printf("%02x", f.payload[i]);
    if (f.payload_size == 0) printf("-");
    print_fields(f);
    printf("\n");
  }
  return 0;
}
