"""Catalogue checks against published values and an independent COBS implementation."""
from __future__ import annotations

import cobs.cobs as reference_cobs
from hypothesis import given, settings, strategies as st

from mitotiani import protocol as P


def test_crc16_ccitt_false_check_value():
    assert P.crc16(b"123456789") == 0x29B1


def test_setpoint_frame_fits_the_budget():
    # DESIGN §5: <= 12 bytes on the wire (MAVLink v2 needs 12 bytes of overhead alone),
    # <= 16 once it carries a MAC (it does: 4 bytes of SipHash-2-4)
    assert len(P.encode(P.Setpoint(left=-31.5, right=31.5, mac=0xFFFFFFFF), seq=200)) <= 16


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=800) | st.lists(st.sampled_from([0, 1, 0xFF]), max_size=800).map(bytes))
def test_cobs_agrees_with_the_cobs_package(data):
    enc = P.cobs_encode(data)
    assert enc == reference_cobs.encode(data)
    assert b"\0" not in enc
    assert P.cobs_decode(enc) == data


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=300))
def test_cobs_decode_accepts_and_refuses_what_the_cobs_package_does(data):
    try:
        want = reference_cobs.decode(data)
    except reference_cobs.DecodeError:
        want = None
    try:
        got = P.cobs_decode(data)
    except P.FrameError as exc:
        assert exc.reason is P.Reject.BAD_COBS
        got = None
    assert got == want
