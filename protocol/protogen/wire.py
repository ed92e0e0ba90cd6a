"""Reference implementation of the wire format, written for clarity rather than speed.

The test vectors come from here, and the generated Python and C++ code are checked against
them, so this file is the executable form of the frame layout in protocol/README.md.
"""
from __future__ import annotations

import math
import struct

from .schema import Field, Message, round_half_away, to_raw_float

FLAGS = 0  # the low nibble of byte 0 is reserved: sent as 0, ignored on receipt


def crc16_ccitt_false(data: bytes) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no final xor."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def cobs_encode(data: bytes) -> bytes:
    """Consistent Overhead Byte Stuffing, one code byte per run of up to 254 non-zero bytes."""
    out = bytearray()
    block = bytearray()
    owed = True  # a closing code byte is owed unless the data ended with a full 254-byte run
    for byte in data:
        if byte == 0:
            out.append(len(block) + 1)
            out += block
            block.clear()
            owed = True
        else:
            block.append(byte)
            owed = True
            if len(block) == 254:
                out.append(0xFF)
                out += block
                block.clear()
                owed = False
    if owed:
        out.append(len(block) + 1)
        out += block
    return bytes(out)


def cobs_decode(data: bytes) -> bytes | None:
    """Inverse of cobs_encode; None when the input is not valid COBS."""
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        if code == 0 or i + code > len(data):
            return None
        out += data[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def raw_value(field: Field, value) -> int | float:
    """Physical value -> the number packed on the wire. Raises ValueError when out of range."""
    if field.type == "f32":
        if not (field.lo <= value <= field.hi):
            raise ValueError(f"{field.name} = {value} outside [{field.lo}, {field.hi}]")
        return float(value)
    if field.scale is not None:
        if not (isinstance(value, (int, float)) and math.isfinite(value) and field.lo <= value <= field.hi):
            raise ValueError(f"{field.name} = {value} outside [{field.lo}, {field.hi}]")
        return round_half_away(to_raw_float(field, value))
    if not (isinstance(value, int) and field.lo <= value <= field.hi):
        raise ValueError(f"{field.name} = {value} outside [{field.lo}, {field.hi}]")
    return value


def frame_bytes(msg: Message, values: dict, seq: int, version: int) -> bytes:
    """The frame before COBS: header, little-endian payload, CRC (LE) over both."""
    payload = struct.pack(msg.struct_format, *(raw_value(f, values[f.name]) for f in msg.fields))
    body = bytes([(version << 4) | FLAGS, msg.id, seq]) + payload
    return body + struct.pack("<H", crc16_ccitt_false(body))


def wire_bytes(frame: bytes) -> bytes:
    return cobs_encode(frame) + b"\x00"


def reference_verdict(seg: bytes, version: int, sizes: dict[int, int], max_encoded: int) -> tuple:
    """The decoder's verdict on one COBS frame (without its 0x00), as a tuple:
    ("FRAME", id, seq, payload) or (reason,). The checks run in this order, on both sides."""
    if len(seg) > max_encoded:
        return ("BAD_LENGTH",)
    if 0 in seg:
        return ("BAD_COBS",)
    raw = cobs_decode(seg)
    if raw is None:
        return ("BAD_COBS",)
    if len(raw) < 5:
        return ("BAD_LENGTH",)
    body, crc = raw[:-2], raw[-2] | (raw[-1] << 8)
    if crc16_ccitt_false(body) != crc:
        return ("BAD_CRC",)
    if body[0] >> 4 != version:
        return ("BAD_VERSION",)
    if body[1] not in sizes:
        return ("UNKNOWN_ID",)
    if len(body) - 3 != sizes[body[1]]:
        return ("BAD_LENGTH",)
    return ("FRAME", body[1], body[2], bytes(body[3:]))


def reference_stream(stream: bytes, version: int, sizes: dict[int, int], max_encoded: int) -> list[tuple]:
    """Verdicts of a byte stream, one per 0x00 that ends a non-empty frame."""
    out = []
    seg = bytearray()
    for byte in stream:
        if byte:
            seg.append(byte)
        elif seg:
            out.append(reference_verdict(bytes(seg), version, sizes, max_encoded))
            seg.clear()
    return out
