// libFuzzer target for the generated C++ stream decoder (clang++ -fsanitize=fuzzer,address,
// undefined). Invariants checked on every input, besides "no crash, no UB":
//  - a verdict only at a 0x00, and at most one per 0x00;
//  - a valid frame decodes as exactly one message, and when that message is in range,
//    re-encoding it and decoding again gives the same id, seq and payload bytes;
//  - its raw:: (integer) form, which the firmware uses, has the same range verdict and,
//    when in range, re-encodes to the same wire bytes as the float message.
#include <stdint.h>
#include <string.h>

#include "mitotiani_protocol.h"

using namespace mitotiani::proto;

namespace {

#define CHECK(cond) \
  do {              \
    if (!(cond)) __builtin_trap(); \
  } while (0)

template <class M>
void round_trip(const Frame& f) {
  M m;
  CHECK(decode(f, &m));
  uint8_t wire[kMaxWireSize];
  const size_t n = encode(m, f.seq, wire, sizeof wire);
  if (n == 0) return;  // decoded values outside the valid range do not re-encode
  CHECK(n <= kMaxWireSize && wire[n - 1] == 0);
  StreamDecoder again;
  for (size_t i = 0; i + 1 < n; ++i) CHECK(again.feed(wire[i]) == Verdict::kNone);
  CHECK(again.feed(wire[n - 1]) == Verdict::kFrame);
  const Frame& g = again.frame();
  CHECK(g.id == f.id && g.seq == f.seq && g.payload_size == f.payload_size);
  CHECK(memcmp(g.payload, f.payload, f.payload_size) == 0);
}

template <class M> struct RawOf;
#define MITOTIANI_RAW_OF(M) \
  template <>               \
  struct RawOf<M> { using type = raw::M; };
MITOTIANI_PROTO_FOR_EACH_MESSAGE(MITOTIANI_RAW_OF)
#undef MITOTIANI_RAW_OF

template <class M>
void same_as_raw(const Frame& f, const M& m) {
  typename RawOf<M>::type r;
  CHECK(decode(f, &r));
  CHECK(first_bad_field(r) == first_bad_field(m));
  uint8_t a[kMaxWireSize], b[kMaxWireSize];
  const size_t n = encode(m, f.seq, a, sizeof a);
  CHECK(encode(r, f.seq, b, sizeof b) == n);
  CHECK(memcmp(a, b, n) == 0);
}

template <class M>
int accepts(const Frame& f) {
  M m;
  if (!decode(f, &m)) return 0;
  round_trip<M>(f);
  same_as_raw(f, m);
  return 1;
}

int dispatch(const Frame& f) {
  int n = 0;
#define MITOTIANI_ACCEPTS(M) n += accepts<M>(f);
  MITOTIANI_PROTO_FOR_EACH_MESSAGE(MITOTIANI_ACCEPTS)
#undef MITOTIANI_ACCEPTS
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  StreamDecoder decoder;
  for (size_t i = 0; i < size; ++i) {
    const Verdict v = decoder.feed(data[i]);
    if (data[i] != 0) CHECK(v == Verdict::kNone);
    if (v != Verdict::kFrame) continue;
    const Frame& f = decoder.frame();
    CHECK(f.payload_size <= kMaxPayloadSize);
    CHECK(dispatch(f) == 1);  // exactly one message type accepts the frame
  }
  return 0;
}
