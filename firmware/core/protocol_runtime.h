// Mitotiani wire protocol: everything that does not depend on the schema. Hand-written, like
// MAVLink's protocol.h beside its generated message headers; firmware/generated/
// mitotiani_protocol.h (written by protocol/generate.py) includes it and adds the messages.
// The Python twin is host/mitotiani/protocol_runtime.py; protocol/README.md is the spec.
//
// Frame before COBS: [version << 4 | flags] [message id] [seq] [payload, little-endian]
// [CRC-16/CCITT-FALSE of all that, little-endian]; on the wire COBS(frame) then 0x00.
//
// Targets an ATmega328P first: no heap, STL, exceptions, virtuals or tables (CRC and COBS
// are computed bit/byte-wise); compiles warning-free as C++14 with host g++/clang++ too.
#ifndef MITOTIANI_PROTOCOL_RUNTIME_H_
#define MITOTIANI_PROTOCOL_RUNTIME_H_

#include <stddef.h>
#include <stdint.h>

namespace mitotiani {
namespace proto {

static_assert(sizeof(float) == 4, "the wire carries IEEE-754 binary32 floats");

constexpr size_t kHeaderSize = 3;
constexpr size_t kCrcSize = 2;

// Outcome of one delimiter; reject numbers equal Python's protocol.Reject.
enum class Verdict : uint8_t {
  kNone = 0,        // no frame ended (or an empty one: 0x00 0x00)
  kBadCobs = 1,     // not valid COBS
  kBadLength = 2,   // too long, shorter than header + CRC, or wrong size for its id
  kBadCrc = 3,      // corrupted in transit
  kUnknownId = 4,   // no message has this id
  kBadVersion = 5,  // another protocol version
  kFrame = 6,       // a valid frame: see StreamDecoder::frame()
};

// A valid frame; payload points into the decoder's buffer.
struct Frame {
  uint8_t flags;
  uint8_t id;
  uint8_t seq;
  uint8_t payload_size;
  const uint8_t* payload;
};

// ---------------------------------------------------------------- CRC and COBS

// CRC-16/CCITT-FALSE, table-free (crc16("123456789") == 0x29B1).
inline uint16_t crc16(const uint8_t* p, size_t n, uint16_t crc = 0xFFFF) {
  while (n--) {
    uint8_t x = static_cast<uint8_t>((crc >> 8) ^ *p++);
    x = static_cast<uint8_t>(x ^ (x >> 4));
    crc = static_cast<uint16_t>((crc << 8) ^ (static_cast<uint16_t>(x) << 12) ^
                                (static_cast<uint16_t>(x) << 5) ^ x);
  }
  return crc;
}

// COBS-encodes in[0..n) into out (no delimiter); returns the encoded length, 0 if cap is short.
inline size_t cobs_encode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t code_at = 0, w = 1;
  uint8_t code = 1;
  bool owed = true;  // a closing code byte, unless the input ended on a full 254-byte run
  if (cap == 0) return 0;
  for (size_t r = 0; r < n; ++r) {
    owed = true;
    if (in[r] == 0) {
      out[code_at] = code;
      code = 1;
      code_at = w++;
      if (w > cap) return 0;
      continue;
    }
    if (w >= cap) return 0;
    out[w++] = in[r];
    if (++code == 0xFF) {
      out[code_at] = code;
      code = 1;
      owed = false;
      if (r + 1 < n) {
        code_at = w++;
        if (w > cap) return 0;
      }
    }
  }
  if (owed) out[code_at] = code;
  return w;
}

// Decodes one COBS frame (without its 0x00) in place; false if it is not valid COBS.
inline bool cobs_decode_in_place(uint8_t* buf, size_t n, size_t* out_len) {
  size_t r = 0, w = 0;
  while (r < n) {
    const uint8_t code = buf[r];
    if (code == 0 || code > n - r) return false;
    ++r;
    for (uint8_t i = 1; i < code; ++i) {
      if (buf[r] == 0) return false;
      buf[w++] = buf[r++];
    }
    if (code != 0xFF && r < n) buf[w++] = 0;
  }
  *out_len = w;
  return true;
}

namespace detail {

inline void put16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void put32(uint8_t* p, uint32_t v) {
  put16(p, static_cast<uint16_t>(v));
  put16(p + 2, static_cast<uint16_t>(v >> 16));
}
inline void putf(uint8_t* p, float v) {
  uint32_t u;
  __builtin_memcpy(&u, &v, 4);
  put32(p, u);
}
inline uint16_t get16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}
inline uint32_t get32(const uint8_t* p) {
  return get16(p) | (static_cast<uint32_t>(get16(p + 2)) << 16);
}
inline float getf(const uint8_t* p) {
  const uint32_t u = get32(p);
  float v;
  __builtin_memcpy(&v, &u, 4);
  return v;
}
// Where the machine is little-endian and an integer-only struct has no padding (the AVR:
// alignment 1), its bytes ARE the payload: encode and decode are one copy, a fraction of
// the byte-wise code (which stays for every other machine).
constexpr bool kLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
template <class M>
constexpr bool is_wire_image() {
  return kLittleEndian && sizeof(M) == static_cast<size_t>(M::kPayloadSize);
}

// A key that orders IEEE-754 bit patterns as the floats they encode, -0 as +0; a NaN falls
// outside every range [key(lo), key(hi)] of finite bounds. Range checks on raw f32 fields
// compare keys, so they need no float library.
constexpr uint32_t f32_key(uint32_t bits) {
  return bits == 0x80000000UL ? 0x80000000UL : ((bits & 0x80000000UL) ? ~bits : (bits | 0x80000000UL));
}

// The fixed-point rule (protocol/README.md): x is the float32 product value * (1/scale);
// the raw value is x rounded half away from zero, exactly. Not (x + 0.5f): that sum is
// itself rounded in float32 (0.49999997f + 0.5f == 1.0f). In range |x| < 2^23, so the cast
// truncates exactly and x - t, the fraction, is exact too.
inline int32_t round_fixed(float x) {
  const int32_t t = static_cast<int32_t>(x);
  const float frac = x - static_cast<float>(t);
  return frac >= 0.5f ? t + 1 : (frac <= -0.5f ? t - 1 : t);
}

// The frame was written at out[1..]: add header and CRC, COBS-stuff it in place (one block,
// since frames are < 254 bytes) and append the delimiter.
inline size_t finish(uint8_t version, uint8_t id, uint8_t seq, size_t payload_size, uint8_t* out) {
  out[1] = static_cast<uint8_t>(version << 4);
  out[2] = id;
  out[3] = seq;
  const size_t body = kHeaderSize + payload_size;
  put16(out + 1 + body, crc16(out + 1, body));
  const size_t frame = body + kCrcSize;
  size_t code_at = 0;
  for (size_t i = 1; i <= frame; ++i) {
    if (out[i] == 0) {
      out[code_at] = static_cast<uint8_t>(i - code_at);
      code_at = i;
    }
  }
  out[code_at] = static_cast<uint8_t>(frame + 1 - code_at);
  out[frame + 1] = 0;
  return frame + 2;
}

}  // namespace detail

// ---------------------------------------------------------------- decoding
// Schema is what the generated header knows: kVersion, kMaxEncodedSize (longest COBS frame
// without its 0x00) and payload_size_of(id) (-1 for an unknown id).

// One COBS frame without its 0x00, decoded in place; the checks run in the order of the
// verdict table in protocol/README.md.
template <class Schema>
Verdict decode_frame_with(uint8_t* buf, size_t n, Frame* f) {
  if (n > Schema::kMaxEncodedSize) return Verdict::kBadLength;
  size_t m = 0;
  if (!cobs_decode_in_place(buf, n, &m)) return Verdict::kBadCobs;
  if (m < kHeaderSize + kCrcSize) return Verdict::kBadLength;
  const size_t body = m - kCrcSize;
  if (crc16(buf, body) != detail::get16(buf + body)) return Verdict::kBadCrc;
  if ((buf[0] >> 4) != Schema::kVersion) return Verdict::kBadVersion;
  const int size = Schema::payload_size_of(buf[1]);
  if (size < 0) return Verdict::kUnknownId;
  if (static_cast<size_t>(size) != body - kHeaderSize) return Verdict::kBadLength;
  f->flags = static_cast<uint8_t>(buf[0] & 0x0F);
  f->id = buf[1];
  f->seq = buf[2];
  f->payload_size = static_cast<uint8_t>(size);
  f->payload = buf + kHeaderSize;
  return Verdict::kFrame;
}

// One received byte at a time; a verdict at each 0x00 that ends a non-empty frame. A frame
// longer than kMaxEncodedSize is dropped as it arrives (kBadLength at its delimiter), so
// the buffer stays bounded and the decoder resynchronises at the next 0x00.
template <class Schema>
class BasicStreamDecoder {
 public:
  constexpr BasicStreamDecoder() : buf_(), len_(0), overflow_(false), frame_() {}

  Verdict feed(uint8_t byte) {
    if (byte != 0) {
      if (len_ < Schema::kMaxEncodedSize) {
        buf_[len_++] = byte;
      } else {
        overflow_ = true;  // keep dropping until the delimiter
      }
      return Verdict::kNone;
    }
    const uint8_t n = len_;
    const bool overflow = overflow_;
    len_ = 0;
    overflow_ = false;
    if (overflow) return Verdict::kBadLength;
    if (n == 0) return Verdict::kNone;
    return decode_frame_with<Schema>(buf_, n, &frame_);
  }

  // Valid after feed() returned kFrame, until the next feed().
  const Frame& frame() const { return frame_; }

  // Forget a partly received frame.
  void reset() {
    len_ = 0;
    overflow_ = false;
  }

 private:
  static_assert(Schema::kMaxEncodedSize < 255, "the length counter is one byte");
  uint8_t buf_[Schema::kMaxEncodedSize];
  uint8_t len_;
  bool overflow_;
  Frame frame_;
};

}  // namespace proto
}  // namespace mitotiani

#endif  // MITOTIANI_PROTOCOL_RUNTIME_H_
