"""The schema-independent half of the Mitotiani wire protocol.

Hand-written, as MAVLink ships its static protocol code beside the generated messages: the
generated `mitotiani.protocol` (protocol/generate.py) holds the messages and their packing,
and builds its `encode`, `decode_frame` and `StreamDecoder` from `Codec` here. Use it through
`mitotiani.protocol`, which re-exports every public name. The C++ twin is
firmware/core/protocol_runtime.h; protocol/README.md is the specification.

Frame before COBS: [version << 4 | flags] [message id] [seq] [payload, little-endian]
[CRC-16/CCITT-FALSE of all of that, little-endian]. On the wire: COBS(frame) then 0x00.
"""
from __future__ import annotations

import binascii
import dataclasses
import enum
import operator
import struct
from typing import ClassVar, NamedTuple
from collections.abc import Callable

from cobs import cobs as _cobs

HEADER_SIZE = 3
CRC_SIZE = 2


class Reject(enum.IntEnum):
    """Why a received frame was dropped (the same numbers as the C++ `Verdict`)."""

    BAD_COBS = 1  # not valid COBS (a code byte points past the end, or a stray zero)
    BAD_LENGTH = 2  # longer than any frame, shorter than header + CRC, or wrong size for its id
    BAD_CRC = 3  # CRC mismatch: corrupted in transit
    UNKNOWN_ID = 4  # valid frame, but no message has this id
    BAD_VERSION = 5  # valid frame from another protocol version


class EncodeError(ValueError):
    """A message cannot be encoded; `.field`, `.value` and `.valid` (lo, hi) say why."""

    def __init__(self, message: str, field: str | None = None, value=None, valid=None):
        super().__init__(message)
        self.field = field
        self.value = value
        self.valid = valid


class FrameError(ValueError):
    """One frame was rejected; `.reason` is a `Reject` member."""

    def __init__(self, reason: Reject, detail: str):
        super().__init__(f"{reason.name}: {detail}")
        self.reason = reason


class FieldSpec(NamedTuple):
    """One field as the schema describes it (min/max are in physical units)."""

    name: str
    wire_type: str
    unit: str
    scale: float | None
    min: float
    max: float
    doc: str


class Frame(NamedTuple):
    """One valid received frame: its sequence number and the decoded message."""

    seq: int
    msg: tuple


# ----------------------------------------------------------------------------- messages

_tuple_eq = tuple.__eq__
_tuple_ne = tuple.__ne__


class MessageBase(tuple):
    """What every message type shares.

    A message is an immutable tuple of its field values in schema order: decoding builds it
    with one tuple.__new__ call, the cheapest object Python has (a frozen dataclass costs
    about twice as much, and telemetry is the host's hottest object). It behaves as a frozen
    dataclass would: keyword construction, equality and hash only between messages of the
    same type, always true (even with no fields), no ordering, FrozenInstanceError on
    assignment, and dataclasses.fields()/replace()/asdict() and vars() work. Being a tuple,
    len(), iteration and indexing give the field values in schema order.
    """

    __slots__ = ()
    FIELDS: ClassVar[tuple[FieldSpec, ...]] = ()

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        # publish the fields the way the dataclasses module reads them, from a real frozen
        # dataclass of the same shape
        twin = dataclasses.make_dataclass(cls.__name__, [(f, cls.__annotations__[f]) for f in cls._fields],
                                          frozen=True)
        cls.__dataclass_fields__ = twin.__dataclass_fields__
        cls.__dataclass_params__ = twin.__dataclass_params__
        for spec in cls.FIELDS:  # help() shows the schema's doc line and range of each field
            getattr(cls, spec.name).__doc__ = _field_doc(spec)

    def __eq__(self, other):
        if other.__class__ is self.__class__:
            return _tuple_eq(self, other)
        # answered here, or tuple.__eq__ would compare the values of another type or a plain tuple
        return False if isinstance(other, tuple) else NotImplemented

    def __ne__(self, other):
        if other.__class__ is self.__class__:
            return _tuple_ne(self, other)
        return True if isinstance(other, tuple) else NotImplemented

    __hash__ = tuple.__hash__

    def __bool__(self) -> bool:
        return True

    def __lt__(self, other):
        return NotImplemented

    __le__ = __gt__ = __ge__ = __lt__

    def __setattr__(self, name, value):
        raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}: messages are immutable "
                                              f"(make a changed copy with dataclasses.replace())")

    def __delattr__(self, name):
        raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}: messages are immutable")

    @property
    def __dict__(self) -> dict:
        """The fields by name (what vars() and a dataclass's __dict__ give)."""
        return dict(zip(self._fields, self))


def _field_doc(spec: FieldSpec) -> str:
    step = f", step {spec.scale!r}" if spec.scale is not None else ""
    return f"{spec.doc}: [{spec.min!r}, {spec.max!r}] {spec.unit}{step}"


def flag_decoder(flag_type: type[enum.IntFlag], mask: int) -> tuple[dict, Callable[[int], enum.IntFlag]]:
    """(cache, decode) for a flags field: IntFlag construction is slow, so decoded values
    come from a cache, filled for every value within `mask` and bounded beyond it."""
    cache = {v: flag_type(v) for v in range(mask + 1)}

    def decode(v: int) -> enum.IntFlag:
        flag = cache.get(v)
        if flag is None:
            flag = flag_type(v)
            if len(cache) < 4096:
                cache[v] = flag
        return flag

    return cache, decode


# ----------------------------------------------------------------------------- encoding


def _range_error(where: str, value, lo, hi, unit: str) -> EncodeError:
    why = "is NaN; the valid range is" if value != value else "is outside"
    return EncodeError(f"{where} = {value!r} {why} [{lo}, {hi}] {unit}",
                       field=where, value=value, valid=(lo, hi))


def _type_error(where: str, value, expected: str) -> EncodeError:
    return EncodeError(f"{where} must be {expected}, got {value!r} ({type(value).__name__})",
                       field=where, value=value)


_F32 = struct.Struct("<f")
_f32_pack, _f32_unpack = _F32.pack, _F32.unpack


def f32(x: float) -> float:
    """x rounded to the nearest IEEE-754 binary32 value (what a C++ float holds)."""
    return _f32_unpack(_f32_pack(x))[0]


def real(value, lo, hi, where, unit) -> float:
    """An f32 field's value, range-checked (the check every scaled field makes too)."""
    try:
        ok = lo <= value <= hi
    except TypeError:
        raise _type_error(where, value, "a number") from None
    if not ok:
        raise _range_error(where, value, lo, hi, unit)
    return float(value)


def fixed(value, inv, scale, lo, hi, where, unit) -> int:
    """Physical value -> wire integer by the rule of protocol/README.md, the C++ encoder's:
    value rounded to float32, times 1/scale (`inv`, else divided by scale) in float32, then
    rounded half away from zero. (A float32 product is exact in a double, and so is
    x + 0.5 below, so the rounding is exact.)"""
    if value.__class__ is not float or not lo <= value <= hi:   # a float in range: as it is
        value = real(value, lo, hi, where, unit)
    if inv:   # every setpoint takes this line: f32() written out saves two calls
        x = _f32_unpack(_f32_pack(_f32_unpack(_f32_pack(value))[0] * inv))[0]
    else:
        x = f32(f32(value) / f32(scale))
    return int(x + 0.5) if x >= 0 else -int(0.5 - x)


def integer(value, lo, hi, where, unit) -> int:
    """An integer field's value, range-checked (NumPy integers welcome, floats refused)."""
    try:
        v = operator.index(value)
    except TypeError:
        raise _type_error(where, value, "an integer") from None
    if not lo <= v <= hi:
        raise _range_error(where, value, lo, hi, unit)
    return v


# ----------------------------------------------------------------------------- framing

_CRC = struct.Struct("<H")
_MAC = struct.Struct("<I")  # an authenticated message's last field
_MAC_SIZE = _MAC.size
pack_mac = _MAC.pack  # an authenticated message's encoder: its payload before the mac, then this
_crc_hqx = binascii.crc_hqx
_cobs_decode = _cobs.decode
_DecodeError = _cobs.DecodeError


def crc16(data) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF); crc16(b"123456789") == 0x29B1."""
    return _crc_hqx(data, 0xFFFF)


def cobs_encode(data) -> bytes:
    """COBS-encode `data` (no delimiter added)."""
    return _cobs.encode(data)


def cobs_decode(data) -> bytes:
    """Inverse of cobs_encode (input without its delimiter); FrameError(BAD_COBS) if invalid."""
    try:
        return _cobs_decode(data)
    except _DecodeError as exc:
        raise FrameError(Reject.BAD_COBS, f"not valid COBS: {exc}") from None


# A decoded frame's builder: the frame (header, payload, CRC) -> its Frame
Builder = Callable[[bytes], Frame]

_REASON_TEXT = {
    Reject.BAD_COBS: "not valid COBS",
    Reject.BAD_LENGTH: "length does not match any message (the longest COBS frame is {max} bytes)",
    Reject.BAD_CRC: "CRC mismatch (corrupted in transit)",
    Reject.UNKNOWN_ID: "no message has this id",
    Reject.BAD_VERSION: "another protocol version (this side speaks version {version})",
}


class Codec:
    """One schema's frames: encode(), decode_frame() and the verdict on one frame.

    `encoders` maps each message type to its payload packer; `decoders` maps each message id
    to (builder, payload size); `signed` maps each authenticated message type to the packer
    of its payload before the mac."""

    def __init__(self, version: int, max_encoded_size: int, encoders: dict[type, Callable[[tuple], bytes]],
                 decoders: dict[int, tuple[Builder, int]],
                 signed: dict[type, Callable[[tuple], bytes]] | None = None):
        self.version = version
        self.max_encoded_size = max_encoded_size
        self._encoders = encoders
        self._signed = signed or {}
        self._version_byte = version << 4  # the reserved flags nibble at 0
        # indexed by a frame's id byte: (frame size, builder) or None for an unknown id
        self.by_id: list[tuple[int, Builder] | None] = [None] * 256
        for msg_id, (build, payload_size) in decoders.items():
            self.by_id[msg_id] = (HEADER_SIZE + payload_size + CRC_SIZE, build)

    def encode(self, msg, seq: int = 0) -> bytes:
        """The complete wire frame of `msg`: COBS(frame) followed by the 0x00 delimiter."""
        payload = self._payload(msg)   # first: it names what is not a message
        return self._frame(msg.MSG_ID, seq, payload)

    def encode_signed(self, msg, seq: int, mac_of: Callable[[int, int, bytes], int]) -> bytes:
        """The wire frame of an authenticated `msg` (its last field is the u32 `mac`) with
        the mac set to mac_of(id, seq, payload before the mac): the payload is packed once,
        not once to be signed and again to be sent. The mac `msg` holds is not read."""
        packer = self._signed.get(msg.__class__)
        if packer is None:
            self._payload(msg)        # first: it names what is not a message
            raise EncodeError(f"{type(msg).__name__} has no mac to sign: only authenticated "
                              f"messages are (send it with encode)")
        payload = packer(msg)
        if seq.__class__ is not int or not 0 <= seq <= 255:
            seq = integer(seq, 0, 255, "seq", "(u8 sequence number)")
        msg_id = msg.MSG_ID
        return self._wire(msg_id, seq, payload + _MAC.pack(mac_of(msg_id, seq, payload)))

    def _payload(self, msg) -> bytes:
        try:
            encoder = self._encoders[msg.__class__]
        except KeyError:
            raise EncodeError(f"cannot encode {type(msg).__name__}: not a protocol message "
                              f"(one of {', '.join(c.__name__ for c in self._encoders)})") from None
        return encoder(msg)

    def _frame(self, msg_id: int, seq: int, payload: bytes) -> bytes:
        if seq.__class__ is not int or not 0 <= seq <= 255:
            seq = integer(seq, 0, 255, "seq", "(u8 sequence number)")
        return self._wire(msg_id, seq, payload)

    def _wire(self, msg_id: int, seq: int, payload: bytes) -> bytes:
        """The frame of a checked seq: header, payload, CRC, in COBS with its delimiter."""
        body = bytes((self._version_byte, msg_id, seq)) + payload
        return _cobs.encode(body + _CRC.pack(_crc_hqx(body, 0xFFFF))) + b"\0"

    def verdict(self, seg: bytes) -> Frame | Reject:
        """One COBS frame without its delimiter -> its Frame, or why it is rejected, checked
        in the order of protocol/README.md (the C++ decoder's)."""
        if len(seg) > self.max_encoded_size:
            return Reject.BAD_LENGTH
        try:
            d = _cobs_decode(seg)
        except _DecodeError:
            return Reject.BAD_COBS
        if len(d) < HEADER_SIZE + CRC_SIZE:
            return Reject.BAD_LENGTH
        if _crc_hqx(d[:-2], 0xFFFF) != d[-2] | (d[-1] << 8):
            return Reject.BAD_CRC
        if d[0] >> 4 != self.version:
            return Reject.BAD_VERSION
        entry = self.by_id[d[1]]
        if entry is None:
            return Reject.UNKNOWN_ID
        if len(d) != entry[0]:
            return Reject.BAD_LENGTH
        return entry[1](d)

    def decode_frame(self, cobs_bytes) -> Frame:
        """Decode one COBS frame given without its 0x00 delimiter; FrameError on rejection."""
        seg = bytes(cobs_bytes)
        result = self.verdict(seg)
        if result.__class__ is Frame:
            return result
        detail = _REASON_TEXT[result].format(max=self.max_encoded_size, version=self.version)
        if result in (Reject.UNKNOWN_ID, Reject.BAD_VERSION):
            raw = _cobs_decode(seg)
            detail += f" (version {raw[0] >> 4}, id {raw[1]})"
        raise FrameError(result, f"{detail}; frame {seg[:16].hex()}{'...' if len(seg) > 16 else ''}")


class StreamDecoder:
    """Decode a byte stream cut anywhere into chunks. Never raises; keeps at most
    MAX_ENCODED_SIZE bytes between calls; a frame longer than that is counted as BAD_LENGTH
    and the decoder resynchronises at the next 0x00. Empty frames (0x00 0x00) are ignored.
    feed(data) returns the valid frames completed; rejected ones are counted in `.rejected`
    (a dict Reject -> count), valid ones in `.frames_ok`; reset() forgets a partial frame.

    A schema's module subclasses it with its `codec`."""

    codec: ClassVar[Codec]
    __slots__ = ("rejected", "frames_ok", "_tail", "_overflow")

    def __init__(self) -> None:
        self.rejected: dict[Reject, int] = dict.fromkeys(Reject, 0)
        self.frames_ok = 0
        self._tail = b""
        self._overflow = False  # the frame being received is already too long

    def feed(self, data) -> list[Frame]:
        """Take the next received bytes (any length, cut anywhere); return the frames they
        complete. Rejected frames are only counted, in `.rejected`."""
        if data.__class__ is not bytes:
            if isinstance(data, (int, str)):  # bytes(5) would be five zero bytes
                raise TypeError(f"StreamDecoder.feed() takes bytes-like data, got {type(data).__name__}")
            data = bytes(data)
        if self._tail:
            data = self._tail + data
        parts = data.split(b"\0")
        tail = parts.pop()
        frames: list[Frame] = []
        if parts:
            if self._overflow:
                self._overflow = False
                self.rejected[Reject.BAD_LENGTH] += 1
                parts[0] = b""
            codec = self.codec
            by_id, version = codec.by_id, codec.version
            append = frames.append
            for seg in parts:
                if not seg:
                    continue  # an empty frame, 0x00 0x00
                # the usual case in a few C calls; anything odd gets the ordered verdict below
                try:
                    d = _cobs_decode(seg)
                    size, build = by_id[d[1]]
                except (_DecodeError, IndexError, TypeError):  # bad COBS, too short, unknown id
                    pass
                else:
                    if (len(d) == size and d[0] >> 4 == version
                            and _crc_hqx(d[:-2], 0xFFFF) == d[-2] | (d[-1] << 8)):
                        append(build(d))
                        continue
                result = codec.verdict(seg)
                if result.__class__ is Frame:
                    append(result)
                else:
                    self.rejected[result] += 1
            self.frames_ok += len(frames)
        if len(tail) > self.codec.max_encoded_size:
            self._overflow = True
            tail = b""
        self._tail = tail
        return frames

    def reset(self) -> None:
        """Forget a partly received frame (counters stay)."""
        self._tail = b""
        self._overflow = False
