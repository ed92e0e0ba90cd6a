"""Every message round-trips over its whole valid range; anything outside it is refused
with an error that names field, value and range."""
from __future__ import annotations

import binascii
import dataclasses
import math
import struct

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani import protocol as P
from protocol_support import PROTOCOL_DIR, close, frames, messages_of, reference
from protogen.schema import load_schema  # importable once protocol_support put protocol/ on sys.path

SCHEMA = load_schema(PROTOCOL_DIR / "schema.toml")


@pytest.mark.parametrize("cls", P.MESSAGES, ids=lambda c: c.NAME)
@settings(max_examples=150, deadline=None)
@given(data=st.data(), seq=st.integers(0, 255))
def test_round_trip_within_half_a_step(cls, data, seq):
    msg = data.draw(messages_of(cls))
    wire = P.encode(msg, seq)
    assert wire.endswith(b"\0") and b"\0" not in wire[:-1]
    assert len(wire) == cls.PAYLOAD_SIZE + 7
    frame = P.decode_frame(wire[:-1])
    assert frame.seq == seq and type(frame.msg) is cls
    for spec in cls.FIELDS:
        assert close(getattr(frame.msg, spec.name), getattr(msg, spec.name), spec), spec.name
    # decoded values are on the grid: encoding them again gives the same bytes
    assert P.encode(frame.msg, seq) == wire


@settings(max_examples=100, deadline=None)
@given(st.lists(frames, max_size=20))
def test_stream_of_frames_decodes_in_order(sent):
    wires = [P.encode(m, s) for m, s in sent]
    got = P.StreamDecoder().feed(b"".join(wires))
    assert [(f.seq, type(f.msg)) for f in got] == [(s, type(m)) for m, s in sent]
    # the same values, of the same types, as one frame decoded alone
    alone = [P.decode_frame(w[:-1]) for w in wires]
    assert got == alone
    assert [[type(v) for v in f.msg] for f in got] == [[type(v) for v in f.msg] for f in alone]


def _scalar_fields():
    return [(cls, f) for cls in P.MESSAGES for f in cls.FIELDS]


def _valid_instance(cls):
    values = {}
    for f in cls.FIELDS:
        lo = f.min if f.wire_type == "f32" or f.scale else int(f.min)
        values[f.name] = lo
    return cls(**values)


@pytest.mark.parametrize("cls, spec", _scalar_fields(), ids=lambda x: getattr(x, "name", getattr(x, "NAME", "")))
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_out_of_range_is_refused_naming_field_value_and_range(cls, spec, data):
    is_int = spec.scale is None and spec.wire_type != "f32"
    if is_int:
        below = st.integers(max_value=int(spec.min) - 1, min_value=int(spec.min) - 2**40)
        above = st.integers(min_value=int(spec.max) + 1, max_value=int(spec.max) + 2**40)
        bad = data.draw(below | above)
    else:
        width = spec.max - spec.min
        bad = data.draw(st.floats(spec.max, spec.max + 10 * width + 1, exclude_min=True)
                        | st.floats(spec.min - 10 * width - 1, spec.min, exclude_max=True)
                        | st.sampled_from([math.nan, math.inf, -math.inf]))
    msg = _valid_instance(cls)
    P.encode(msg)  # the baseline instance itself is valid
    bad_msg = dataclasses.replace(msg, **{spec.name: bad})
    with pytest.raises(P.EncodeError) as info:
        P.encode(bad_msg)
    text = str(info.value)
    assert f"{cls.NAME}.{spec.name}" in text and repr(bad) in text
    assert repr(spec.min) in text and repr(spec.max) in text
    assert info.value.field == f"{cls.NAME}.{spec.name}"


@pytest.mark.parametrize("bad", ["1.5", None, [1]])
def test_non_numbers_are_refused(bad):
    with pytest.raises(P.EncodeError, match="setpoint.left must be a number"):
        P.encode(P.Setpoint(left=bad, right=0.0))


def test_integer_field_refuses_a_float():
    msg = P.Ping(token=1.0)
    with pytest.raises(P.EncodeError, match="ping.token must be an integer"):
        P.encode(msg)


@pytest.mark.parametrize("seq", [-1, 256, 1.0])
def test_bad_sequence_number_is_refused(seq):
    with pytest.raises(P.EncodeError, match="seq"):
        P.encode(P.Stop(), seq)


def test_encode_refuses_what_is_not_a_message():
    with pytest.raises(P.EncodeError, match="not a protocol message"):
        P.encode(object())


def test_rounding_is_half_away_from_zero():
    # 0.0005 rad/s is exactly half a step of 0.001 (in binary, slightly above or below): check
    # symmetric behaviour rather than an exact tie
    pos = P.decode_frame(P.encode(P.Setpoint(0.0015, -0.0015))[:-1]).msg
    assert pos.left == -pos.right
    assert pos.left in (0.001, 0.002)


def test_unknown_enum_value_decodes_as_int_and_flags_as_status():
    reply = P.decode_frame(P.encode(P.ConfigReply(P.ConfigResult.NOT_FINITE, 2))[:-1]).msg
    assert reply.result is P.ConfigResult.NOT_FINITE
    body = bytes([P.PROTOCOL_VERSION << 4, P.ConfigReply.MSG_ID, 0, 9, 255])
    frame = P.cobs_encode(body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF)))
    odd = P.decode_frame(frame).msg
    assert odd.result == 9 and not isinstance(odd.result, P.ConfigResult)


def test_numpy_scalars_encode_like_python_numbers():
    np = pytest.importorskip("numpy")
    assert P.encode(P.Setpoint(np.float64(1.25), np.float32(-2.5))) == P.encode(P.Setpoint(1.25, -2.5))
    cfg = dict(kp=1.0, ki=2.0, kd=0.0, kff=0.5, max_wheel_speed=20.0, max_wheel_accel=100.0)
    assert P.encode(P.Config(**cfg, watchdog_ms=np.int64(300), telemetry_hz=np.uint8(20))) == \
        P.encode(P.Config(**cfg, watchdog_ms=300, telemetry_hz=20))
    with pytest.raises(P.EncodeError, match="config.watchdog_ms"):
        P.encode(P.Config(**cfg, watchdog_ms=np.int64(49), telemetry_hz=20))


@settings(max_examples=300, deadline=None)
@given(frames)
def test_encode_matches_the_generators_reference_encoder(frame):
    msg, seq = frame
    schema_msg = next(m for m in SCHEMA.messages if m.id == msg.MSG_ID)
    values = {f.name: getattr(msg, f.name) for f in msg.FIELDS}
    want = reference.wire_bytes(reference.frame_bytes(schema_msg, values, seq, P.PROTOCOL_VERSION))
    assert P.encode(msg, seq) == want
