"""The Python module against the shared vectors (the C++ side checks the same ones)."""
from __future__ import annotations

import math

import pytest

from protocol_support import load_vectors, python_verdicts
from mitotiani import protocol as P

VECTORS = load_vectors()


def test_vectors_belong_to_this_schema():
    assert VECTORS["fingerprint"] == P.FINGERPRINT
    assert VECTORS["protocol_version"] == P.PROTOCOL_VERSION
    assert VECTORS["max_encoded_size"] == P.MAX_ENCODED_SIZE


@pytest.mark.parametrize("vec", VECTORS["valid"], ids=lambda v: v["name"])
def test_valid_vector_encodes_to_exact_bytes_and_decodes_back(vec):
    cls = P.MESSAGE_BY_NAME[vec["message"]]
    msg = cls(**vec["fields"])
    wire = bytes.fromhex(vec["wire"])
    assert P.encode(msg, vec["seq"]) == wire
    frame = P.decode_frame(wire[:-1])
    assert frame.seq == vec["seq"]
    assert type(frame.msg) is cls
    for spec in cls.FIELDS:
        got, want = getattr(frame.msg, spec.name), vec["fields"][spec.name]
        # fixed-point vector values are exact multiples of the scale: only float rounding remains
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12), spec.name
    assert P.encode(frame.msg, frame.seq) == wire


@pytest.mark.parametrize("vec", VECTORS["malformed"], ids=lambda v: v["name"])
def test_malformed_vector_verdicts(vec):
    stream = bytes.fromhex(vec["stream"])
    got = [v[0] for v in python_verdicts(stream)]
    assert got == vec["verdicts"]
    # the same stream in one piece gives the same counts
    dec = P.StreamDecoder()
    dec.feed(stream)
    for reason in P.Reject:
        assert dec.rejected[reason] == vec["verdicts"].count(reason.name)
    assert dec.frames_ok == vec["verdicts"].count("FRAME")


@pytest.mark.parametrize("vec", VECTORS["cobs"], ids=lambda v: f"{len(v['raw']) // 2}B")
def test_cobs_vectors(vec):
    raw, enc = bytes.fromhex(vec["raw"]), bytes.fromhex(vec["encoded"])
    assert P.cobs_encode(raw) == enc
    assert P.cobs_decode(enc) == raw


def test_crc_vectors():
    for vec in VECTORS["crc16"]:
        assert P.crc16(bytes.fromhex(vec["data"])) == vec["crc"]


@pytest.mark.parametrize("vec", VECTORS["out_of_range"], ids=lambda v: v["name"])
def test_out_of_range_vector_is_refused(vec):
    # the C++ test refuses the same messages (encode() returns 0, first_bad_field() = index)
    cls = P.MESSAGE_BY_NAME[vec["message"]]
    fields = {k: (math.nan if v == "nan" else v) for k, v in vec["fields"].items()}
    with pytest.raises(P.EncodeError) as info:
        P.encode(cls(**fields))
    assert info.value.field == f"{cls.NAME}.{vec['field']}"
    assert cls.FIELDS[vec["index"]].name == vec["field"]


def test_every_ranged_field_has_out_of_range_vectors():
    covered = {(v["message"], v["field"]) for v in VECTORS["out_of_range"]}
    for cls in P.MESSAGES:
        for spec in cls.FIELDS:
            full = spec.scale is None and spec.wire_type != "f32" and (spec.min, spec.max) in [
                (0, 2**8 - 1), (0, 2**16 - 1), (0, 2**32 - 1), (-2**31, 2**31 - 1)]
            assert full or (cls.NAME, spec.name) in covered, spec.name
