// SipHash-2-4 (Aumasson & Bernstein, 2012): the MAC of authenticated frames. A 64-bit
// ARX PRF with a 128-bit key, made for short inputs; the reference vectors (key 00..0f,
// messages 00, 00 01, ...) are in firmware/tests/test_siphash.cpp. Python's side is the
// siphash24 package. One-shot over a buffer: every MAC'd message fits on the stack.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "hot_path.h"

#if defined(__AVR__)
#include <avr/pgmspace.h>
// The rounds in assembly (targets/avr/siphash_rounds.S): ~400 cycles a round, not ~650.
extern "C" void mt_sip_rounds(void* v, uint8_t n);
#endif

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

MT_HOT_INLINE void store32(uint8_t* p, uint32_t v) {
  for (uint8_t i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

// v0..v3 as 32 little-endian bytes: the outer steps are byte loops (small), and the AVR's
// assembly rounds work on them in place.
struct State {
  uint8_t v[32];
#if defined(__AVR__)
  void rounds(uint8_t n) { mt_sip_rounds(v, n); }
#else
  void rounds(uint8_t n) {
    Word a = {load32(v), load32(v + 4)}, b = {load32(v + 8), load32(v + 12)},
         c = {load32(v + 16), load32(v + 20)}, d = {load32(v + 24), load32(v + 28)};
    while (n--) {
      add(a, b); rotl16(b); rotr3(b); xor_in(b, a); swap_halves(a);  // b <<< 13, a <<< 32
      add(c, d); rotl16(d); xor_in(d, c);                            // d <<< 16
      add(a, d); rotl24(d); rotr3(d); xor_in(d, a);                  // d <<< 21
      add(c, b); rotl16(b); rotl1(b); xor_in(b, c); swap_halves(c);  // b <<< 17, c <<< 32
    }
    const Word w[4] = {a, b, c, d};
    for (uint8_t i = 0; i < 4; ++i) {
      store32(v + 8 * i, w[i].lo);
      store32(v + 8 * i + 4, w[i].hi);
    }
  }
#endif
  void compress(const uint8_t* m) {
    for (uint8_t i = 0; i < 8; ++i) v[24 + i] ^= m[i];
    rounds(2);
    for (uint8_t i = 0; i < 8; ++i) v[i] ^= m[i];
  }
};

// "somepseudorandomlygeneratedbytes", the initial v0..v3 as little-endian bytes; in flash
// on the AVR (a const table would be copied to its 2 KB of RAM).
#if defined(__AVR__)
const uint8_t kInit[32] PROGMEM = {
#else
const uint8_t kInit[32] = {
#endif
    0x75, 0x65, 0x73, 0x70, 0x65, 0x6d, 0x6f, 0x73, 0x6d, 0x6f, 0x64, 0x6e, 0x61, 0x72, 0x6f, 0x64,
    0x61, 0x72, 0x65, 0x6e, 0x65, 0x67, 0x79, 0x6c, 0x73, 0x65, 0x74, 0x79, 0x62, 0x64, 0x65, 0x74};
inline uint8_t init_byte(uint8_t i) {
#if defined(__AVR__)
  return pgm_read_byte(&kInit[i]);
#else
  return kInit[i];
#endif
}

}  // namespace sip_detail

// The 64-bit SipHash-2-4 tag of in[0..n) under key[0..16), little-endian in tag[0..8).
inline MT_NOINLINE void siphash24(const uint8_t* key, const uint8_t* in, size_t n, uint8_t* tag) {
  using namespace sip_detail;
  State s;
  for (uint8_t i = 0; i < 32; ++i) s.v[i] = static_cast<uint8_t>(init_byte(i) ^ key[i & 15]);  // k0 k1 k0 k1
  for (size_t at = 0;; at += 8) {
    uint8_t block[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    const bool last = n - at < 8;  // the final block: the tail, zeros, the length's low byte
    const uint8_t take = last ? static_cast<uint8_t>(n - at) : 8;
    for (uint8_t i = 0; i < take; ++i) block[i] = in[at + i];
    if (last) block[7] = static_cast<uint8_t>(n);
    s.compress(block);
    if (last) break;
  }
  s.v[16] ^= 0xFF;
  s.rounds(4);
  for (uint8_t i = 0; i < 8; ++i) tag[i] = static_cast<uint8_t>(s.v[i] ^ s.v[8 + i] ^ s.v[16 + i] ^ s.v[24 + i]);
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
