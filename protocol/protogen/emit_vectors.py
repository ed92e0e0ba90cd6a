"""Shared test vectors: protocol/vectors.json for pytest, protocol/cpp/vectors.inc for the C++
test. Both come from the reference encoder (protogen.wire), so the generated Python and C++
code are each checked against the same independent bytes."""
from __future__ import annotations

import json
import random
import struct

from . import wire
from .schema import Field, Message, Schema

_SEED = 20261212  # fixed: the vectors must not change unless the schema does


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _value(f: Field, kind: str, rng: random.Random):
    """A valid value of `f`: its minimum, maximum, something near zero, or a random one.
    Fixed-point values are exact multiples of the scale so that float32 and float64 round them
    to the same wire integer."""
    if f.scale is not None:
        rlo, rhi = f.raw_range
        raw = {"min": rlo, "max": rhi, "zero": min(max(0, rlo), rhi)}.get(kind)
        if raw is None:
            raw = rng.randint(rlo, rhi)
        inv = f.inverse_scale
        return raw / inv if inv else raw * f.scale
    if f.type == "f32":
        x = {"min": f.lo, "max": f.hi, "zero": min(max(0.0, f.lo), f.hi)}.get(kind)
        if x is None:
            x = rng.uniform(f.lo, f.hi)
        y = _f32(x)
        return y if f.lo <= y <= f.hi else f.lo
    if kind == "random":
        return rng.randint(f.lo, f.hi)
    return {"min": f.lo, "max": f.hi, "zero": min(max(0, f.lo), f.hi)}[kind]


def valid_vectors(schema: Schema) -> list[dict]:
    rng = random.Random(_SEED)
    out = []
    for m in schema.messages:
        kinds = ["zero"] if not m.fields else ["min", "max", "zero", "random", "random"]
        for k, kind in enumerate(kinds):
            values = {f.name: _value(f, kind, rng) for f in m.fields}
            seq = [0, 255, 1, rng.randint(0, 255), rng.randint(0, 255)][k]
            frame = wire.frame_bytes(m, values, seq, schema.protocol_version)
            out.append({"name": f"{m.name}#{k}_{kind}", "message": m.name, "seq": seq,
                        "fields": values, "frame": frame.hex(), "wire": wire.wire_bytes(frame).hex()})
    return out


def _sizes(schema: Schema) -> dict[int, int]:
    return {m.id: m.payload_size for m in schema.messages}


def malformed_vectors(schema: Schema) -> list[dict]:
    """Byte streams (delimiters included) and the verdict of each 0x00 that ends a frame."""
    v = schema.protocol_version
    sp = next(m for m in schema.messages if m.name == "setpoint")
    big = max(schema.messages, key=lambda m: m.payload_size)
    rng = random.Random(_SEED + 1)

    def frame(m: Message, seq: int) -> bytes:
        values = {f.name: _value(f, "random", rng) for f in m.fields}
        return wire.frame_bytes(m, values, seq, v)

    def with_crc(body: bytes) -> bytes:
        return body + struct.pack("<H", wire.crc16_ccitt_false(body))

    good = frame(sp, 7)
    long_good = frame(big, 9)
    enc = wire.cobs_encode(long_good)
    flipped = bytearray(good)
    flipped[4] ^= 0x10
    unused_id = next(i for i in range(255, 0, -1) if i not in _sizes(schema))
    cases = {
        "bad_crc": wire.wire_bytes(bytes(flipped)),
        "bad_crc_in_crc": wire.wire_bytes(good[:-1] + bytes([good[-1] ^ 0x01])),
        "bad_cobs_code_past_end": bytes([0x09, 0x11, 0x22]) + b"\x00",
        "truncated_frame": enc[:len(enc) // 2] + b"\x00",
        "truncated_to_header": wire.cobs_encode(long_good[:4]) + b"\x00",
        "too_long": bytes(rng.randint(1, 255) for _ in range(schema.max_encoded_size + 1)) + b"\x00",
        "too_long_then_resync": bytes([0x55] * 300) + b"\x00" + wire.wire_bytes(good),
        "unknown_id": wire.wire_bytes(with_crc(bytes([v << 4, unused_id, 3]) + bytes(4))),
        "wrong_version": wire.wire_bytes(with_crc(bytes([((v + 1) & 0xF) << 4, sp.id, 3]) + good[3:-2])),
        "payload_too_short_for_id": wire.wire_bytes(with_crc(good[:-3])),
        "payload_too_long_for_id": wire.wire_bytes(with_crc(good[:-2] + b"\x01")),
        "empty_frames": b"\x00\x00\x00",
        "flags_nibble_ignored": wire.wire_bytes(with_crc(bytes([(v << 4) | 0x5]) + good[1:-2])),
        "concatenated": wire.wire_bytes(good) + wire.wire_bytes(long_good),
        "garbage_then_flush_then_frame": bytes([0x13, 0x37, 0xAB]) + b"\x00" + wire.wire_bytes(good),
        "garbage_glued_to_frame": bytes([0x13, 0x37, 0xAB]) + wire.wire_bytes(good),
        "no_delimiter_yet": wire.cobs_encode(good),
        "single_code_byte": b"\x01\x00",
    }
    out = []
    for name, stream in cases.items():
        verdicts = wire.reference_stream(stream, v, _sizes(schema), schema.max_encoded_size)
        out.append({"name": name, "stream": stream.hex(),
                    "verdicts": [vd[0] for vd in verdicts]})
    return out


def out_of_range_vectors(schema: Schema) -> list[dict]:
    """One message per field and side (just below min, just above max, NaN) that both
    encoders must refuse; the other fields hold valid values."""
    rng = random.Random(_SEED + 2)
    out = []
    for m in schema.messages:
        for f in m.fields:
            tlo, thi = f.type_range
            if f.is_float:
                step = f.scale if f.scale is not None else max(1e-3, 1e-3 * (f.hi - f.lo))
                bad = [("below", f.lo - step), ("above", f.hi + step)]
                bad += [("nan", "nan")]
            else:  # a value the C++ integer type can hold
                bad = ([("below", f.lo - 1)] if f.lo > tlo else []) + ([("above", f.hi + 1)] if f.hi < thi else [])
            for side, value in bad:
                fields = {g.name: _value(g, "random", rng) for g in m.fields}
                fields[f.name] = value
                out.append({"name": f"{m.name}.{f.name}_{side}", "message": m.name, "field": f.name,
                            "index": f.index, "fields": fields})
    return out


def cobs_vectors() -> list[dict]:
    cases = [b"", b"\x00", b"\x00\x00", b"\x11\x22\x00\x33", b"\x11\x00", bytes(range(1, 255)),
             bytes(range(1, 256)), bytes(range(0, 256)), bytes([1] * 254) + b"\x00", bytes([7] * 600)]
    return [{"raw": c.hex(), "encoded": wire.cobs_encode(c).hex()} for c in cases]


def vectors(schema: Schema) -> dict:
    return {
        "comment": "GENERATED by protocol/generate.py from protocol/schema.toml; do not edit",
        "protocol_version": schema.protocol_version,
        "fingerprint": schema.fingerprint,
        "max_encoded_size": schema.max_encoded_size,
        "crc16": [{"data": b"123456789".hex(), "crc": 0x29B1}, {"data": "", "crc": 0xFFFF}],
        "cobs": cobs_vectors(),
        "valid": valid_vectors(schema),
        "malformed": malformed_vectors(schema),
        "out_of_range": out_of_range_vectors(schema),
    }


def emit_vectors_json(schema: Schema) -> str:
    return json.dumps(vectors(schema), indent=1) + "\n"


def _c_bytes(data: bytes) -> str:
    if not data:
        return "{0}"  # zero-length arrays are not C++; sizes are passed separately
    return "{" + ", ".join(f"0x{b:02X}" for b in data) + "}"


def _c_value(f: Field, value, schema: Schema) -> str:
    if value == "nan":
        return "NAN"
    if f.enum:
        return f"static_cast<{schema.enums[f.enum].class_name}>({value})"
    if f.is_float:
        r = repr(float(value))
        return (r if ("." in r or "e" in r) else r + ".0") + "f"
    if f.type == "u32":
        return f"{value}UL"
    if f.type == "i32":
        return f"static_cast<int32_t>({value}LL)"
    return str(value)


def emit_vectors_inc(schema: Schema) -> str:
    """C++ form of the vectors; included by protocol/cpp/test_vectors.cpp, which defines the
    Checker whose `valid`, `same`, `stream` and `cobs` members these lines call."""
    data = vectors(schema)
    by_name = {m.name: m for m in schema.messages}
    lines = ["// GENERATED by protocol/generate.py from protocol/schema.toml; do not edit.",
             "// Included by protocol/cpp/test_vectors.cpp inside namespace mitotiani::proto.", ""]
    for i, vec in enumerate(data["valid"]):
        lines.append(f"static const uint8_t kValid{i}[] = {_c_bytes(bytes.fromhex(vec['wire']))};")
    for i, vec in enumerate(data["malformed"]):
        stream = bytes.fromhex(vec["stream"])
        lines.append(f"static const uint8_t kStream{i}[] = {_c_bytes(stream)};")
        codes = [f"Verdict::k{''.join(p.title() for p in v.split('_'))}" for v in vec["verdicts"]]
        lines.append(f"static const Verdict kVerdicts{i}[] = {{{', '.join(codes) or 'Verdict::kNone'}}};")
    for i, vec in enumerate(data["cobs"]):
        lines.append(f"static const uint8_t kCobsRaw{i}[] = {_c_bytes(bytes.fromhex(vec['raw']))};")
        lines.append(f"static const uint8_t kCobsEnc{i}[] = {_c_bytes(bytes.fromhex(vec['encoded']))};")
    lines += ["", "template <class Checker>", "void run_vectors(Checker& c) {"]
    for i, vec in enumerate(data["valid"]):
        m = by_name[vec["message"]]
        lines.append(f"  {{  // {vec['name']}")
        lines.append(f"    {m.class_name} m{{}};")
        for f in m.fields:
            lines.append(f"    m.{f.name} = {_c_value(f, vec['fields'][f.name], schema)};")
        lines.append(f"    {m.class_name} d{{}};")
        lines.append(f'    if (c.valid("{vec["name"]}", m, {vec["seq"]}, kValid{i}, sizeof kValid{i}, &d)) {{')
        for f in m.fields:
            tol = (f.scale * 1e-3) if f.scale is not None else 0.0
            if f.enum:
                lines.append(f'      c.same("{vec["name"]}.{f.name}", static_cast<int>(d.{f.name}), '
                             f"static_cast<int>(m.{f.name}), 0.0);")
            else:
                lines.append(f'      c.same("{vec["name"]}.{f.name}", d.{f.name}, m.{f.name}, {tol!r});')
        lines += ["    }", "  }"]
    for vec in data["out_of_range"]:
        m = by_name[vec["message"]]
        lines.append(f"  {{  // {vec['name']}")
        lines.append(f"    {m.class_name} m{{}};")
        for f in m.fields:
            lines.append(f"    m.{f.name} = {_c_value(f, vec['fields'][f.name], schema)};")
        lines.append(f'    c.refused("{vec["name"]}", m, {vec["index"]});')
        lines.append("  }")
    for i, vec in enumerate(data["malformed"]):
        n_stream = len(bytes.fromhex(vec["stream"]))
        lines.append(f'  c.stream("{vec["name"]}", kStream{i}, {n_stream}, kVerdicts{i}, {len(vec["verdicts"])});')
    for i, vec in enumerate(data["cobs"]):
        lines.append(f"  c.cobs(kCobsRaw{i}, {len(bytes.fromhex(vec['raw']))}, kCobsEnc{i}, "
                     f"{len(bytes.fromhex(vec['encoded']))});")
    lines += ["}", ""]
    return "\n".join(lines)
