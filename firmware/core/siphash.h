// SipHash-2-4 (Aumasson & Bernstein, 2012): the MAC of authenticated frames. A 64-bit
// ARX PRF with a 128-bit key, made for short inputs; the reference vectors (key 00..0f,
// messages 00, 00 01, ...) are in firmware/tests/test_siphash.cpp. Python's side is the
// siphash24 package. One-shot over a buffer: every MAC'd message fits on the stack.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "hot_path.h"

namespace mitotiani {

constexpr size_t kSipKeySize = 16;

namespace sip_detail {

// A 64-bit word as two 32-bit halves: avr-gcc's uint64_t shifts are library loops
// (12,200 cycles per setpoint MAC with them), while its 32-bit shifts by 16, 24 or 31
// and small counts are register moves. A rotation by 32 is a swap of the halves.
struct Word {
  uint32_t lo, hi;
};

MT_HOT_INLINE void add(Word& x, const Word& y) {
  x.lo += y.lo;
  x.hi += y.hi + (x.lo < y.lo ? 1u : 0u);
}
MT_HOT_INLINE void xor_in(Word& x, const Word& y) {
  x.lo ^= y.lo;
  x.hi ^= y.hi;
}
MT_HOT_INLINE void swap_halves(Word& x) {  // <<< 32
  const uint32_t t = x.lo;
  x.lo = x.hi;
  x.hi = t;
}
MT_HOT_INLINE void rotl16(Word& x) {
  const uint32_t lo = (x.lo << 16) | (x.hi >> 16);
  x.hi = (x.hi << 16) | (x.lo >> 16);
  x.lo = lo;
}
MT_HOT_INLINE void rotl1(Word& x) {
  const uint32_t lo = (x.lo << 1) | (x.hi >> 31);
  x.hi = (x.hi << 1) | (x.lo >> 31);
  x.lo = lo;
}
MT_HOT_INLINE void rotr3(Word& x) {
  const uint32_t lo = (x.lo >> 3) | (static_cast<uint32_t>(static_cast<uint8_t>(x.hi << 5)) << 24);
  x.hi = (x.hi >> 3) | (static_cast<uint32_t>(static_cast<uint8_t>(x.lo << 5)) << 24);
  x.lo = lo;
}
MT_HOT_INLINE void rotl24(Word& x) {
  const uint32_t lo = (x.lo << 24) | (x.hi >> 8);
  x.hi = (x.hi << 24) | (x.lo >> 8);
  x.lo = lo;
}

MT_HOT_INLINE uint32_t load32(const uint8_t* p) {
  return p[0] | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}

struct State {
  Word v0, v1, v2, v3;
  MT_HOT_FUNCTION void rounds(uint8_t n) {
    Word a = v0, b = v1, c = v2, d = v3;  // locals: the compiler keeps more in registers
    while (n--) {
      add(a, b); rotl16(b); rotr3(b); xor_in(b, a); swap_halves(a);  // b <<< 13, a <<< 32
      add(c, d); rotl16(d); xor_in(d, c);                            // d <<< 16
      add(a, d); rotl24(d); rotr3(d); xor_in(d, a);                  // d <<< 21
      add(c, b); rotl16(b); rotl1(b); xor_in(b, c); swap_halves(c);  // b <<< 17, c <<< 32
    }
    v0 = a;
    v1 = b;
    v2 = c;
    v3 = d;
  }
  MT_HOT_INLINE void compress(const Word& m) {
    xor_in(v3, m);
    rounds(2);
    xor_in(v0, m);
  }
};

}  // namespace sip_detail

// The 64-bit SipHash-2-4 tag of in[0..n) under key[0..16), little-endian in tag[0..8).
inline MT_HOT_FUNCTION void siphash24(const uint8_t* key, const uint8_t* in, size_t n, uint8_t* tag) {
  using namespace sip_detail;
  const Word k0 = {load32(key), load32(key + 4)}, k1 = {load32(key + 8), load32(key + 12)};
  State s = {{k0.lo ^ 0x70736575u, k0.hi ^ 0x736f6d65u}, {k1.lo ^ 0x6e646f6du, k1.hi ^ 0x646f7261u},
             {k0.lo ^ 0x6e657261u, k0.hi ^ 0x6c796765u}, {k1.lo ^ 0x79746573u, k1.hi ^ 0x74656462u}};
  const size_t full = n & ~static_cast<size_t>(7);
  for (size_t i = 0; i < full; i += 8) s.compress(Word{load32(in + i), load32(in + i + 4)});
  uint8_t last[8] = {0, 0, 0, 0, 0, 0, 0, static_cast<uint8_t>(n)};
  for (uint8_t i = 0; i < (n & 7); ++i) last[i] = in[full + i];
  s.compress(Word{load32(last), load32(last + 4)});
  s.v2.lo ^= 0xFF;
  s.rounds(4);
  const Word t = {s.v0.lo ^ s.v1.lo ^ s.v2.lo ^ s.v3.lo, s.v0.hi ^ s.v1.hi ^ s.v2.hi ^ s.v3.hi};
  for (uint8_t i = 0; i < 4; ++i) {
    tag[i] = static_cast<uint8_t>(t.lo >> (8 * i));
    tag[4 + i] = static_cast<uint8_t>(t.hi >> (8 * i));
  }
}

// The same as one 64-bit number (the reference vectors' form).
inline uint64_t siphash24(const uint8_t* key, const uint8_t* in, size_t n) {
  uint8_t tag[8];
  siphash24(key, in, n, tag);
  uint64_t v = 0;
  for (uint8_t i = 8; i-- > 0;) v = (v << 8) | tag[i];
  return v;
}

}  // namespace mitotiani
