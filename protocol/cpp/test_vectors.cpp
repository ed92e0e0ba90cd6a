// Checks the generated C++ protocol against the shared vectors (protocol/cpp/vectors.inc,
// generated from the same data as protocol/vectors.json): exact encoded bytes, decoded
// values, re-encoding, values each encoder must refuse, stream verdicts of malformed input,
// COBS and CRC catalogue values.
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
    return true;
  }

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

}  // namespace proto
}  // namespace mitotiani

int main() {
  using namespace mitotiani::proto;
  Checker c;
  run_vectors(c);
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  ++c.checks;
  if (crc16(check, sizeof check) != 0x29B1) {
    printf("FAIL crc16(\"123456789\") = 0x%04X, want 0x29B1\n", crc16(check, sizeof check));
    ++c.failures;
  }
  printf("%d checks, %d failures\n", c.checks, c.failures);
  return c.failures == 0 ? 0 : 1;
}
