"""The stream decoder on what a robot sends: many frames of one type whose zero bytes come and
go (idle counters, small numbers), then corrupted. Every verdict must be the reference
decoder's, and every frame the one decode_frame gives for the same bytes; a frame that differs
from a good one only in version, id, length or CRC is refused for that reason."""
from __future__ import annotations

from hypothesis import given, settings, strategies as st

from mitotiani import protocol as P
from protocol_support import (SIZES, field_values, mutate, mutations_of, python_verdicts,
                              reference, reference_verdicts)

ROBOT_TO_HOST = [P.Telemetry, P.Pong, P.Identity, P.ConfigReply]


def zero_rich(spec: P.FieldSpec, cls) -> st.SearchStrategy:
    """Valid values of one field, mostly ones whose wire bytes are 0x00 (or 0xFF) in places."""
    lo, hi = spec.min, spec.max
    step = spec.scale if spec.scale is not None else 1
    edges = [v * step for v in (0, 1, -1, 255, 256, -256, 65535, 65536)]
    values = [v for v in edges if lo <= v <= hi]
    if values and spec.wire_type != "f32" and cls.__annotations__[spec.name] in ("int", "float"):
        return st.one_of(st.sampled_from(values), field_values(spec, cls))
    return field_values(spec, cls)


def frames_of(cls) -> st.SearchStrategy:
    msg = st.builds(cls, **{f.name: zero_rich(f, cls) for f in cls.FIELDS})
    return st.tuples(msg, st.sampled_from([0, 1, 255]) | st.integers(0, 255))


def one_type_stream(cls) -> st.SearchStrategy:
    return st.lists(frames_of(cls), min_size=2, max_size=25).map(
        lambda fs: b"".join(P.encode(m, s) for m, s in fs))


corruptions = mutations_of(["flip", "set", "insert", "delete"], max_pos=5000, max_size=5)


def assert_like_reference(stream: bytes, cuts=()) -> None:
    got = python_verdicts(stream, cuts)
    want = reference_verdicts(stream)
    assert [v[0] for v in got] == [v[0] for v in want]
    segments = [s for s in stream.split(b"\0")[:-1] if s]
    assert len(segments) == len(want)
    for g, seg in zip(got, segments):
        if g[0] == "FRAME":
            # repr, not ==: a corrupted config can decode to a NaN gain, and NaN != NaN
            assert repr(g[1]) == repr(P.decode_frame(seg))


@settings(max_examples=120, deadline=None)
@given(st.sampled_from(ROBOT_TO_HOST + [P.Setpoint, P.Config]).flatmap(one_type_stream),
       corruptions, st.lists(st.integers(0, 1500), max_size=6))
def test_frames_of_one_type_with_moving_zeros_decode_as_the_reference_says(stream, ops, cuts):
    assert_like_reference(mutate(stream, ops), cuts)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of([frames_of(c) for c in ROBOT_TO_HOST]), min_size=2, max_size=30), corruptions)
def test_a_robot_stream_of_mixed_types_decodes_as_the_reference_says(sent, ops):
    assert_like_reference(mutate(b"".join(P.encode(m, s) for m, s in sent), ops))


def _reframe(frame: bytes, *, version: int | None = None, msg_id: int | None = None) -> bytes:
    """A frame with the same layout of zeros but another version nibble or id, and a valid CRC."""
    body = bytearray(P.cobs_decode(frame[:-1])[:-2])
    if version is not None:
        body[0] = version << 4
    if msg_id is not None:
        body[1] = msg_id
    return P.cobs_encode(bytes(body) + P.crc16(bytes(body)).to_bytes(2, "little")) + b"\0"


def _code_bytes(seg: bytes) -> list[tuple[int, int]]:
    """The COBS chain of a valid frame: (position, value) of every code byte."""
    out, i = [], 0
    while i < len(seg):
        out.append((i, seg[i]))
        i += seg[i]
    return out


def test_a_frame_like_a_good_one_but_for_version_id_length_or_crc_is_refused_for_that():
    msg = P.Telemetry(1000, 0, 0, 0.0, 0.0, 0.0, 0.0, P.Status(0), 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    unknown_id = next(i for i in range(1, 256) if i not in SIZES)
    for seq in range(256):  # one whose variants keep the chain (their new CRC may hold a zero)
        wire = P.encode(msg, seq)
        data_at = next(i for i in range(5, len(wire) - 3) if P.cobs_decode(wire[:-1])[i - 1])
        cases = [(_reframe(wire, version=P.PROTOCOL_VERSION + 1), P.Reject.BAD_VERSION),
                 (_reframe(wire, msg_id=unknown_id), P.Reject.UNKNOWN_ID),
                 (_reframe(wire, msg_id=P.Pong.MSG_ID), P.Reject.BAD_LENGTH),
                 (wire[:data_at] + bytes([wire[data_at] ^ 0x01 or 0x02]) + wire[data_at + 1:], P.Reject.BAD_CRC)]
        if all(_code_bytes(bad[:-1]) == _code_bytes(wire[:-1]) for bad, _ in cases):
            break
    for bad, reason in cases:
        assert reference.reference_stream(bad, P.PROTOCOL_VERSION, SIZES, P.MAX_ENCODED_SIZE) == [(reason.name,)]
        dec = P.StreamDecoder()
        assert dec.feed(wire) == [P.Frame(seq, msg)]
        assert dec.feed(bad) == []
        assert dec.rejected[reason] == 1 and sum(dec.rejected.values()) == 1
        assert dec.feed(wire) == [P.Frame(seq, msg)]  # and the decoder is still in step
