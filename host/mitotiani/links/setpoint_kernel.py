"""A signed setpoint's wire frame in one compiled call (numba, as the control step's): the
host's per-frame sending was ~5 µs of Python per robot in a dozen calls (two float32
roundings, packing, SipHash-2-4, CRC, COBS). The same bytes as protocol.encode_signed with
links/frame_auth.FrameSigner's MAC (tests/links/test_setpoint_kernel.py holds them equal);
anything but a float in range takes that Python encoder, which names what is wrong."""
from __future__ import annotations

import numpy as np

from mitotiani.compiled import compiled

MAX_FRAME = 32          # COBS of header, payload, mac and CRC, then the 0x00; a setpoint's is 15


@compiled
def _rotl(x, b):
    return (x << np.uint64(b)) | (x >> np.uint64(64 - b))


@compiled
def _sipround(v0, v1, v2, v3):
    v0 += v1
    v1 = _rotl(v1, 13)
    v1 ^= v0
    v0 = _rotl(v0, 32)
    v2 += v3
    v3 = _rotl(v3, 16)
    v3 ^= v2
    v0 += v3
    v3 = _rotl(v3, 21)
    v3 ^= v0
    v2 += v1
    v1 = _rotl(v1, 17)
    v1 ^= v2
    v2 = _rotl(v2, 32)
    return v0, v1, v2, v3


@compiled
def siphash24(k0, k1, data, n):
    """SipHash-2-4 of data[:n] (uint8) under the key (k0, k1) (its two little-endian halves)."""
    v0 = k0 ^ np.uint64(0x736F6D6570736575)
    v1 = k1 ^ np.uint64(0x646F72616E646F6D)
    v2 = k0 ^ np.uint64(0x6C7967656E657261)
    v3 = k1 ^ np.uint64(0x7465646279746573)
    full = n - n % 8
    for i in range(0, full, 8):
        m = np.uint64(0)
        for j in range(8):
            m |= np.uint64(data[i + j]) << np.uint64(8 * j)
        v3 ^= m
        v0, v1, v2, v3 = _sipround(v0, v1, v2, v3)
        v0, v1, v2, v3 = _sipround(v0, v1, v2, v3)
        v0 ^= m
    last = np.uint64(n & 0xFF) << np.uint64(56)
    for j in range(n - full):
        last |= np.uint64(data[full + j]) << np.uint64(8 * j)
    v3 ^= last
    v0, v1, v2, v3 = _sipround(v0, v1, v2, v3)
    v0, v1, v2, v3 = _sipround(v0, v1, v2, v3)
    v0 ^= last
    v2 ^= np.uint64(0xFF)
    for _ in range(4):
        v0, v1, v2, v3 = _sipround(v0, v1, v2, v3)
    return v0 ^ v1 ^ v2 ^ v3


@compiled
def _fixed(value, inv):
    """protocol_runtime.fixed of a float in range with a 1/scale: float32 roundings, then
    half away from zero."""
    x = np.float64(np.float32(np.float64(np.float32(value)) * inv))
    return np.int64(x + 0.5) if x >= 0 else -np.int64(0.5 - x)


@compiled
def encode(left, right, seq, counter, k0, k1, version_byte, msg_id, inv, out):
    """out[:size] <- the wire frame of setpoint(left, right) with this seq, signed with
    this replay counter; returns size."""
    body = np.empty(16, np.uint8)
    body[0], body[1], body[2] = version_byte, msg_id, seq
    a, b = _fixed(left, inv), _fixed(right, inv)
    body[3], body[4] = a & 0xFF, (a >> 8) & 0xFF
    body[5], body[6] = b & 0xFF, (b >> 8) & 0xFF
    signed = np.empty(9, np.uint8)            # counter u32, id u8, the payload before the mac
    for j in range(4):
        signed[j] = (counter >> (8 * j)) & 0xFF
    signed[4] = msg_id
    for j in range(4):
        signed[5 + j] = body[3 + j]
    mac = siphash24(k0, k1, signed, 9)
    for j in range(4):
        body[7 + j] = np.uint8((mac >> np.uint64(8 * j)) & np.uint64(0xFF))
    n = 11
    crc = 0xFFFF                              # CRC-16/CCITT-FALSE (binascii.crc_hqx)
    for i in range(n):
        crc ^= np.int64(body[i]) << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    body[n], body[n + 1] = crc & 0xFF, crc >> 8
    n += 2
    code_at, k, code = 0, 1, 1                # COBS (no block reaches 254 bytes here)
    for i in range(n):
        if body[i] == 0:
            out[code_at] = code
            code_at, code = k, 1
            k += 1
        else:
            out[k] = body[i]
            k += 1
            code += 1
    out[code_at] = code
    out[k] = 0
    return k + 1


def _layout():
    """(version byte, message id, 1/scale, lo, hi) of the schema's setpoint when it is the
    frame `encode` builds (two i16 wheel fields with one integer 1/scale and range, then the
    u32 mac; protogen's inverse_scale rule); None otherwise, and the links use Python."""
    import math

    from mitotiani import protocol
    fields = protocol.Setpoint.FIELDS
    if (len(fields) != 3 or [f.wire_type for f in fields] != ["i16", "i16", "u32"]
            or not protocol.Setpoint.AUTHENTICATED or fields[0][3:6] != fields[1][3:6]):
        return None
    scale, lo, hi = fields[0].scale, fields[0].min, fields[0].max
    if scale is None:
        return None
    inv = round(1.0 / scale)
    if not (inv >= 1 and math.isclose(inv * scale, 1.0, rel_tol=1e-12)):
        return None
    return protocol.StreamDecoder.codec.version << 4, protocol.Setpoint.MSG_ID, float(inv), float(lo), float(hi)


LAYOUT = _layout()
