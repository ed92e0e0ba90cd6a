// Checks the generated C++ protocol against the shared vectors (protocol/cpp/vectors.inc,
// generated from the same data as protocol/vectors.json): exact encoded bytes, decoded
// values, re-encoding, values each encoder must refuse, stream verdicts of malformed input,
// COBS and CRC catalogue values; and the raw:: (integer) messages the firmware uses against
// the float ones: same bytes, same range verdicts.
// Exit code 0 when everything matches; each mismatch is printed.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mitotiani_protocol.h"

namespace mitotiani {
namespace proto {

#include "vectors.inc"

class Checker {
 public:
  int failures = 0;
  int checks = 0;

  template <class M>
  bool valid(const char* name, const M& m, uint8_t seq, const uint8_t* wire, size_t n, M* decoded) {
    uint8_t out[kMaxWireSize + 8];
    ++checks;
    const size_t len = encode(m, seq, out, sizeof out);
    if (len != n || memcmp(out, wire, n) != 0) return fail(name, "encode() differs from the vector");
    if (encode(m, seq, out, n - 1) != 0) return fail(name, "encode() ignored a too small buffer");
    StreamDecoder d;
    for (size_t i = 0; i + 1 < n; ++i) {
      if (d.feed(wire[i]) != Verdict::kNone) return fail(name, "verdict before the delimiter");
    }
    if (d.feed(wire[n - 1]) != Verdict::kFrame) return fail(name, "vector not decoded as a frame");
    if (d.frame().seq != seq) return fail(name, "wrong sequence number");
    if (!decode(d.frame(), decoded)) return fail(name, "decode() refused its own message");
    if (encode(*decoded, seq, out, sizeof out) != n || memcmp(out, wire, n) != 0) {
      return fail(name, "re-encoding the decoded message changed the bytes");
    }
    if (!raw_round_trip(d.frame(), out, sizeof out) || memcmp(out, wire, n) != 0) {
      return fail(name, "the raw message did not re-encode to the vector");
    }
    return true;
  }

  // Decode f as its raw message and encode that again into out; false if either step fails.
  static bool raw_round_trip(const Frame& f, uint8_t* out, size_t cap) {
    switch (f.id) {
#define MT_RAW_CASE(M)                                       \
  case raw::M::kId: {                                        \
    raw::M m;                                                \
    return decode(f, &m) && encode(m, f.seq, out, cap) != 0; \
  }
      MITOTIANI_PROTO_FOR_EACH_MESSAGE(MT_RAW_CASE)
#undef MT_RAW_CASE
      default:
        return false;
    }
  }

  // The raw range check (integers, ordered float keys) and the float one agree on every
  // payload: decode the same frame both ways and compare first_bad_field().
  template <class M>
  void same_verdict(const char* name, const uint8_t* payload) {
    ++checks;
    const Frame f{0, M::kId, 0, static_cast<uint8_t>(M::kPayloadSize), payload};
    M m;
    typename RawOf<M>::type r{};  // printed below even when decode() fails
    if (!decode(f, &m) || !decode(f, &r) || first_bad_field(m) != first_bad_field(r)) {
      printf("FAIL %s: raw first_bad_field() %d, float %d\n", name, first_bad_field(r), first_bad_field(m));
      ++failures;
    }
  }
  template <class M> struct RawOf;

  template <class M>
  void refused(const char* name, const M& m, int index) {
    uint8_t out[kMaxWireSize];
    ++checks;
    if (first_bad_field(m) != index) {
      printf("FAIL %s: first_bad_field() = %d, want %d\n", name, first_bad_field(m), index);
      ++failures;
    }
    if (encode(m, 0, out, sizeof out) != 0) {
      printf("FAIL %s: an out-of-range value was encoded\n", name);
      ++failures;
    }
  }

  void same(const char* name, double got, double want, double tol) {
    ++checks;
    if (!(fabs(got - want) <= tol + 1e-6 * fabs(want))) {
      printf("FAIL %s: got %.9g, want %.9g\n", name, got, want);
      ++failures;
    }
  }

  void stream(const char* name, const uint8_t* data, size_t n, const Verdict* want, size_t n_want) {
    ++checks;
    StreamDecoder d;
    size_t k = 0;
    for (size_t i = 0; i < n; ++i) {
      const Verdict v = d.feed(data[i]);
      if (v == Verdict::kNone) continue;
      if (k >= n_want || v != want[k]) {
        printf("FAIL %s: verdict #%u is %u, want %u\n", name, static_cast<unsigned>(k),
               static_cast<unsigned>(v), k < n_want ? static_cast<unsigned>(want[k]) : 0u);
        ++failures;
        return;
      }
      ++k;
    }
    if (k != n_want) {
      printf("FAIL %s: %u verdicts, want %u\n", name, static_cast<unsigned>(k), static_cast<unsigned>(n_want));
      ++failures;
    }
  }

  void cobs(const uint8_t* raw, size_t n_raw, const uint8_t* enc, size_t n_enc) {
    ++checks;
    static uint8_t out[1024];
    const size_t len = cobs_encode(raw, n_raw, out, sizeof out);
    if (len != n_enc || memcmp(out, enc, n_enc) != 0) {
      printf("FAIL cobs_encode of %u bytes\n", static_cast<unsigned>(n_raw));
      ++failures;
      return;
    }
    if (n_enc > 0 && cobs_encode(raw, n_raw, out, n_enc - 1) != 0) {
      printf("FAIL cobs_encode ignored a too small buffer (%u bytes)\n", static_cast<unsigned>(n_raw));
      ++failures;
    }
    size_t m = 0;
    memcpy(out, enc, n_enc);
    if (!cobs_decode_in_place(out, n_enc, &m) || m != n_raw || memcmp(out, raw, m) != 0) {
      printf("FAIL cobs_decode_in_place of %u bytes\n", static_cast<unsigned>(n_raw));
      ++failures;
    }
  }

 private:
  bool fail(const char* name, const char* what) {
    printf("FAIL %s: %s\n", name, what);
    ++failures;
    return false;
  }
};

#define MT_RAW_OF(M) \
  template <>          \
  struct Checker::RawOf<M> { using type = raw::M; };
MITOTIANI_PROTO_FOR_EACH_MESSAGE(MT_RAW_OF)
#undef MT_RAW_OF

// Random payloads for every message, then config gains at and around their bounds, both
// zeros, NaNs and infinities (the cases an ordered bit key could get wrong).
void raw_verdicts(Checker& c) {
  uint32_t state = 12345;
  uint8_t p[kMaxPayloadSize];
  for (int i = 0; i < 20000; ++i) {
    for (uint8_t& b : p) {
      state = state * 1664525u + 1013904223u;
      b = static_cast<uint8_t>(state >> 24);
    }
#define MT_SAME(M) c.same_verdict<M>(#M " random", p);
    MITOTIANI_PROTO_FOR_EACH_MESSAGE(MT_SAME)
#undef MT_SAME
  }
  const float specials[] = {0.0f, -0.0f, 1.0f, 10.0f, nextafterf(10.0f, 20.0f), nextafterf(10.0f, 0.0f),
                            100.0f, nextafterf(100.0f, 200.0f), nextafterf(1.0f, 2.0f), -1e-45f, 1e-45f,
                            -5.0f, INFINITY, -INFINITY, NAN, -NAN, 3.0e38f};
  Config cfg{};
  cfg.max_wheel_speed = 25.0f;
  cfg.max_wheel_accel = 120.0f;
  cfg.watchdog_ms = 300;
  for (float x : specials) {
    for (int field = 0; field < 4; ++field) {
      Config m = cfg;
      float* gains[4] = {&m.kp, &m.ki, &m.kd, &m.kff};
      *gains[field] = x;
      // the payload as a host could send it, bypassing encode()'s range check
      for (int g = 0; g < 4; ++g) memcpy(p + 4 * g, gains[g], 4);
      detail::put16(p + 16, 25000);
      detail::put16(p + 18, 1200);
      detail::put16(p + 20, 300);
      p[22] = 20;
      c.same_verdict<Config>("Config special gain", p);
    }
  }
}

}  // namespace proto
}  // namespace mitotiani

int main() {
  using namespace mitotiani::proto;
  Checker c;
  run_vectors(c);
  raw_verdicts(c);
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  ++c.checks;
  if (crc16(check, sizeof check) != 0x29B1) {
    printf("FAIL crc16(\"123456789\") = 0x%04X, want 0x29B1\n", crc16(check, sizeof check));
    ++c.failures;
  }
  printf("%d checks, %d failures\n", c.checks, c.failures);
  return c.failures == 0 ? 0 : 1;
}
