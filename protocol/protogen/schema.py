"""Load protocol/schema.toml, validate it and compute the schema fingerprint.

Everything downstream (emitters, vectors) works on the validated `Schema` objects, so a bad
schema is reported once, here, with the message and field that are wrong.
"""
from __future__ import annotations

import math
import re
import struct
import tomllib
import zlib
from dataclasses import dataclass
from pathlib import Path

# wire type -> (struct code, size in bytes, minimum, maximum); f32 bounds are the float32 limits
WIRE_TYPES = {
    "u8": ("B", 1, 0, 0xFF),
    "u16": ("H", 2, 0, 0xFFFF),
    "u32": ("I", 4, 0, 0xFFFFFFFF),
    "i8": ("b", 1, -0x80, 0x7F),
    "i16": ("h", 2, -0x8000, 0x7FFF),
    "i32": ("i", 4, -0x80000000, 0x7FFFFFFF),
    "f32": ("f", 4, -3.4028234663852886e38, 3.4028234663852886e38),
}
HEADER_SIZE = 3  # [version << 4 | flags] [message id] [sequence number]
CRC_SIZE = 2
DIRECTIONS = ("host_to_robot", "robot_to_host", "both")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_FIELD_KEYS = {"name", "type", "unit", "scale", "min", "max", "doc", "enum", "flags"}
_MESSAGE_KEYS = {"name", "id", "direction", "doc", "fields", "authenticated"}
MAC_FIELD = "mac"  # the last field of an authenticated message: its truncated SipHash-2-4 tag


class SchemaError(ValueError):
    """The schema is malformed; the message names the message/field and what to fix."""


def camel(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_"))


@dataclass(frozen=True)
class Field:
    name: str
    type: str
    unit: str
    doc: str
    index: int
    offset: int
    scale: float | None = None  # physical = raw * scale
    lo: float | int = 0  # valid range in physical units (inclusive)
    hi: float | int = 0
    enum: str | None = None
    flags: str | None = None

    @property
    def code(self) -> str:
        return WIRE_TYPES[self.type][0]

    @property
    def size(self) -> int:
        return WIRE_TYPES[self.type][1]

    @property
    def is_float(self) -> bool:
        """The program sees a float: a fixed-point field or an f32."""
        return self.scale is not None or self.type == "f32"

    @property
    def inverse_scale(self) -> int | None:
        """1/scale when it is an integer (0.001 -> 1000): multiplying by it is exact where
        dividing by the scale is not, so both sides use it."""
        if self.scale is None:
            return None
        inv = round(1.0 / self.scale)
        return inv if inv >= 1 and math.isclose(inv * self.scale, 1.0, rel_tol=1e-12) else None

    @property
    def type_range(self) -> tuple[float | int, float | int]:
        return WIRE_TYPES[self.type][2], WIRE_TYPES[self.type][3]

    @property
    def raw_range(self) -> tuple[int, int] | None:
        """Range of the wire integer for a fixed-point field."""
        if self.scale is None:
            return None
        return round_half_away(to_raw_float(self, self.lo)), round_half_away(to_raw_float(self, self.hi))

    @property
    def range_is_full_type(self) -> tuple[bool, bool]:
        """Whether the lower/upper bound is the wire type's own (then no check is generated)."""
        tlo, thi = self.type_range
        if self.scale is not None or self.type == "f32":
            return False, False
        return self.lo == tlo, self.hi == thi


@dataclass(frozen=True)
class Message:
    name: str
    id: int
    direction: str
    doc: str
    fields: tuple[Field, ...]
    authenticated: bool = False  # carries a MAC (protocol/README.md, "Authenticated frames")

    @property
    def class_name(self) -> str:
        return camel(self.name)

    @property
    def payload_size(self) -> int:
        return sum(f.size for f in self.fields)

    @property
    def struct_format(self) -> str:
        return "<" + "".join(f.code for f in self.fields)

    @property
    def frame_size(self) -> int:
        return HEADER_SIZE + self.payload_size + CRC_SIZE

    @property
    def wire_size(self) -> int:
        """Bytes on the wire: COBS adds one byte per started 254-byte block, plus the 0x00."""
        return self.frame_size + 1 + self.frame_size // 254 + 1


@dataclass(frozen=True)
class Bit:
    name: str
    doc: str
    value: int


@dataclass(frozen=True)
class FlagSet:
    name: str
    doc: str
    bits: tuple[Bit, ...]

    @property
    def class_name(self) -> str:
        return camel(self.name)

    @property
    def mask(self) -> int:
        return (1 << len(self.bits)) - 1


@dataclass(frozen=True)
class EnumSet:
    name: str
    doc: str
    values: tuple[str, ...]

    @property
    def class_name(self) -> str:
        return camel(self.name)


@dataclass(frozen=True)
class Schema:
    protocol_version: int
    messages: tuple[Message, ...]
    flags: dict[str, FlagSet]
    enums: dict[str, EnumSet]
    source: str

    @property
    def max_payload_size(self) -> int:
        return max(m.payload_size for m in self.messages)

    @property
    def max_frame_size(self) -> int:
        return HEADER_SIZE + self.max_payload_size + CRC_SIZE

    @property
    def max_encoded_size(self) -> int:
        """Longest COBS-encoded frame, without its delimiter: the stream decoder's buffer."""
        return self.max_frame_size + 1 + self.max_frame_size // 254

    def canonical_text(self) -> str:
        """Every layout fact that both sides must agree on, one line each, docs excluded.
        Its CRC-32 is the fingerprint (same idea as MAVLink's CRC_EXTRA, for the whole schema)."""
        lines = [f"protocol_version {self.protocol_version}"]
        for fs in sorted(self.flags.values(), key=lambda f: f.name):
            lines.append(f"flags {fs.name} " + " ".join(b.name for b in fs.bits))
        for es in sorted(self.enums.values(), key=lambda e: e.name):
            lines.append(f"enum {es.name} " + " ".join(es.values))
        for m in sorted(self.messages, key=lambda m: m.id):
            lines.append(f"message {m.id} {m.name} {m.direction}" + (" authenticated" if m.authenticated else ""))
            for f in m.fields:
                scale = "-" if f.scale is None else repr(float(f.scale))
                lines.append(
                    f"  field {f.name} {f.type} unit={f.unit} scale={scale} "
                    f"min={float(f.lo)!r} max={float(f.hi)!r} enum={f.enum or '-'} flags={f.flags or '-'}"
                )
        return "\n".join(lines) + "\n"

    @property
    def fingerprint(self) -> int:
        return zlib.crc32(self.canonical_text().encode("utf-8")) & 0xFFFFFFFF


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def to_raw_float(field: Field, value: float) -> float:
    """The first half of the fixed-point rule (protocol/README.md), as both encoders compute
    it: the value rounded to float32, times 1/scale (else divided by the scale) in float32."""
    inv = field.inverse_scale
    return _f32(_f32(value) * inv) if inv is not None else _f32(_f32(value) / _f32(field.scale))


def round_half_away(x: float) -> int:
    """The second half: round half away from zero (exact for a float32 x held in a double)."""
    return int(x + 0.5) if x >= 0 else -int(0.5 - x)


def _fail(where: str, what: str) -> SchemaError:
    return SchemaError(f"schema: {where}: {what}")


def _check_name(where: str, name: object) -> str:
    if not isinstance(name, str) or not _NAME.match(name):
        raise _fail(where, f"name {name!r} must be lower_snake_case (a-z, 0-9, _), starting with a letter")
    return name


def _number(where: str, key: str, value: object) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _fail(where, f"{key} = {value!r} must be a finite number")
    return value


def _load_flags(raw: dict) -> dict[str, FlagSet]:
    out = {}
    for name, spec in raw.items():
        where = f"flags.{_check_name('flags', name)}"
        bits = spec.get("bits")
        if not isinstance(bits, list) or not bits:
            raise _fail(where, "needs a non-empty list `bits`")
        if len(bits) > 32:
            raise _fail(where, f"{len(bits)} bits do not fit a u32")
        seen = set()
        parsed = []
        for i, bit in enumerate(bits):
            bname = _check_name(f"{where}.bits[{i}]", bit.get("name"))
            if bname in seen:
                raise _fail(where, f"bit name {bname!r} appears twice")
            seen.add(bname)
            parsed.append(Bit(bname, str(bit.get("doc", "")), 1 << i))
        out[name] = FlagSet(name, str(spec.get("doc", "")), tuple(parsed))
    return out


def _load_enums(raw: dict) -> dict[str, EnumSet]:
    out = {}
    for name, spec in raw.items():
        where = f"enums.{_check_name('enums', name)}"
        values = spec.get("values")
        if not isinstance(values, list) or not values:
            raise _fail(where, "needs a non-empty list `values`")
        for v in values:
            _check_name(where, v)
        if len(set(values)) != len(values):
            raise _fail(where, "values must be unique")
        out[name] = EnumSet(name, str(spec.get("doc", "")), tuple(values))
    return out


def _load_field(where: str, spec: dict, index: int, offset: int, flags, enums) -> Field:
    unknown = set(spec) - _FIELD_KEYS
    if unknown:
        raise _fail(where, f"unknown key(s) {sorted(unknown)}; known: {sorted(_FIELD_KEYS)}")
    name = _check_name(where, spec.get("name"))
    wtype = spec.get("type")
    if wtype not in WIRE_TYPES:
        raise _fail(where, f"type {wtype!r} is not one of {list(WIRE_TYPES)}")
    unit = spec.get("unit")
    if not isinstance(unit, str) or not unit:
        raise _fail(where, 'needs a `unit` (use "1" for plain numbers and flags)')
    tlo, thi = WIRE_TYPES[wtype][2], WIRE_TYPES[wtype][3]
    scale = spec.get("scale")
    enum, flag = spec.get("enum"), spec.get("flags")
    if scale is not None:
        scale = _number(where, "scale", scale)
        if scale <= 0:
            raise _fail(where, f"scale = {scale} must be positive")
        if wtype == "f32":
            raise _fail(where, "an f32 field carries its value directly; remove `scale`")
        if WIRE_TYPES[wtype][1] == 4:
            raise _fail(where, "a fixed-point 32-bit field loses precision in a float; use f32 or a 16-bit type")
        if "min" not in spec or "max" not in spec:
            raise _fail(where, "a fixed-point field needs an explicit `min` and `max` in physical units")
    if enum is not None or flag is not None:
        if scale is not None or wtype == "f32" or wtype.startswith("i"):
            raise _fail(where, "enum and flags fields must be unsigned integers without a scale")
        if enum is not None and flag is not None:
            raise _fail(where, "a field is either an enum or a flag set, not both")
    if enum is not None:
        if enum not in enums:
            raise _fail(where, f"enum {enum!r} is not defined; defined: {sorted(enums)}")
        if "min" in spec or "max" in spec:
            raise _fail(where, "an enum field's range comes from its values; remove min/max")
        lo, hi = 0, len(enums[enum].values) - 1
    elif flag is not None:
        if flag not in flags:
            raise _fail(where, f"flags {flag!r} is not defined; defined: {sorted(flags)}")
        if "min" in spec or "max" in spec:
            raise _fail(where, "a flags field's range comes from its bits; remove min/max")
        lo, hi = 0, flags[flag].mask
    else:
        lo = _number(where, "min", spec["min"]) if "min" in spec else tlo
        hi = _number(where, "max", spec["max"]) if "max" in spec else thi
    if lo > hi:
        raise _fail(where, f"min {lo} > max {hi}")
    if scale is None and wtype != "f32" and (lo != int(lo) or hi != int(hi)):
        raise _fail(where, f"an integer field needs integer min/max, got [{lo}, {hi}]")
    field = Field(name, wtype, unit, str(spec.get("doc", "")), index, offset, scale,
                  lo if (scale is not None or wtype == "f32") else int(lo),
                  hi if (scale is not None or wtype == "f32") else int(hi), enum, flag)
    if scale is not None:
        rlo, rhi = field.raw_range
        if rlo < tlo or rhi > thi:
            raise _fail(where, f"range [{lo}, {hi}] / scale {scale} = raw [{rlo}, {rhi}] "
                               f"does not fit {wtype} [{tlo}, {thi}]; widen the type or coarsen the scale")
        # float32 arithmetic on the robot must round a bound to the same raw value as here
        if abs(to_raw_float(field, hi) - rhi) > 0.49 or abs(to_raw_float(field, lo) - rlo) > 0.49:
            raise _fail(where, f"range [{lo}, {hi}] is not (close to) a multiple of scale {scale}")
    elif lo < tlo or hi > thi:
        raise _fail(where, f"range [{lo}, {hi}] does not fit {wtype} [{tlo}, {thi}]")
    return field


def load_schema(path: Path) -> Schema:
    text = Path(path).read_text(encoding="utf-8")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SchemaError(f"schema: {path}: not valid TOML: {exc}") from None
    version = raw.get("protocol_version")
    if not isinstance(version, int) or isinstance(version, bool) or not 0 <= version <= 15:
        raise _fail("protocol_version", f"{version!r} must be an integer 0..15 (it is the high nibble of byte 0)")
    flags = _load_flags(raw.get("flags", {}))
    enums = _load_enums(raw.get("enums", {}))
    messages, ids, names = [], {}, {}
    for k, spec in enumerate(raw.get("message", [])):
        unknown = set(spec) - _MESSAGE_KEYS
        where = f"message[{k}] {spec.get('name', '?')}"
        if unknown:
            raise _fail(where, f"unknown key(s) {sorted(unknown)}; known: {sorted(_MESSAGE_KEYS)}")
        name = _check_name(where, spec.get("name"))
        mid = spec.get("id")
        if not isinstance(mid, int) or isinstance(mid, bool) or not 0 <= mid <= 255:
            raise _fail(where, f"id {mid!r} must be an integer 0..255")
        if mid in ids:
            raise _fail(where, f"id {mid} is already used by {ids[mid]!r}")
        if name in names:
            raise _fail(where, f"name {name!r} is used twice")
        ids[mid], names[name] = name, mid
        direction = spec.get("direction")
        if direction not in DIRECTIONS:
            raise _fail(where, f"direction {direction!r} must be one of {list(DIRECTIONS)}")
        fields, offset, seen = [], 0, set()
        for i, fspec in enumerate(spec.get("fields", [])):
            field = _load_field(f"{name}.fields[{i}] {fspec.get('name', '?')}", fspec, i, offset, flags, enums)
            if field.name in seen:
                raise _fail(name, f"field {field.name!r} appears twice")
            if field.name in ("msg_id", "name", "payload_size", "fields"):
                raise _fail(name, f"field name {field.name!r} is reserved")
            seen.add(field.name)
            fields.append(field)
            offset += field.size
        authenticated = spec.get("authenticated", False)
        if not isinstance(authenticated, bool):
            raise _fail(where, f"authenticated = {authenticated!r} must be true or false")
        if authenticated and direction != "host_to_robot":
            raise _fail(where, "only host_to_robot messages are authenticated (the robot checks the MAC)")
        if authenticated and (not fields or fields[-1].name != MAC_FIELD or fields[-1].type != "u32"):
            raise _fail(where, f"an authenticated message ends with the field {{ name = \"{MAC_FIELD}\", type = \"u32\" }}")
        if not authenticated and any(f.name == MAC_FIELD for f in fields):
            raise _fail(where, f"field name {MAC_FIELD!r} is reserved for authenticated messages")
        msg = Message(name, mid, direction, str(spec.get("doc", "")), tuple(fields), authenticated)
        if msg.frame_size > 253:
            raise _fail(where, f"frame of {msg.frame_size} bytes exceeds 253 (one COBS block)")
        messages.append(msg)
    if not messages:
        raise _fail(str(path), "defines no [[message]]")
    class_names = [m.class_name for m in messages] + [f.class_name for f in flags.values()] + [e.class_name for e in enums.values()]
    dup = {c for c in class_names if class_names.count(c) > 1}
    if dup:
        raise _fail(str(path), f"generated type names collide: {sorted(dup)}")
    return Schema(version, tuple(messages), flags, enums, text)
