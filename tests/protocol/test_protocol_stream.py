"""The stream decoder on hostile input: never raises, never yields a frame that was not sent
beyond what CRC-16 allows, resynchronises, stays bounded, ignores chunking, takes any
bytes-like input, keeps no memory per frame, and agrees verdict by verdict with the
generator's reference decoder."""
from __future__ import annotations

import gc
import random
import tracemalloc

import pytest
from hypothesis import given, settings, strategies as st

from protocol_support import (SIZES, frames, mutate, mutations_of, python_verdicts, reference,
                              reference_verdicts)
from mitotiani import protocol as P


def _wires(sent) -> list[bytes]:
    return [P.encode(m, s) for m, s in sent]


def _rewire(got) -> list[bytes]:
    """Decoded frames back to bytes: exact, since decoded values lie on the fixed-point grid
    (comparing messages would trip over the quantisation of what was sent)."""
    out = []
    for f in got:
        try:
            out.append(P.encode(f.msg, f.seq))
        except P.EncodeError:  # only a frame that was never sent can hold out-of-range values
            out.append(b"not sent: " + repr(f).encode())
    return out


mutations = mutations_of(["flip", "insert", "delete", "truncate", "duplicate"], max_pos=10_000,
                         min_size=1, max_size=6)
streams = st.one_of(
    st.binary(max_size=400),
    st.lists(st.sampled_from([0, 1, 2, 0xFF, 0x10, 0x03]), max_size=300).map(bytes),
    st.lists(frames, max_size=6).map(lambda fs: b"".join(P.encode(m, s) for m, s in fs)),
    # frames, garbage, delimiters and zero-free runs around the length limit, mixed
    st.lists(st.one_of(frames.map(lambda f: P.encode(*f)), st.binary(max_size=30), st.just(b"\0"),
                       st.binary(min_size=40, max_size=100).map(lambda b: b.replace(b"\0", b"\x07"))),
             max_size=10).map(b"".join),
)


@settings(max_examples=300, deadline=None)
@given(streams, st.lists(st.integers(0, 400), max_size=8))
def test_matches_the_reference_decoder_verdict_by_verdict(stream, cuts):
    got = python_verdicts(stream, cuts)
    want = reference_verdicts(stream)
    assert [v[0] for v in got] == [v[0] for v in want]
    for g, w in zip(got, want):
        if g[0] == "FRAME":
            frame = g[1]
            assert (frame.msg.MSG_ID, frame.seq) == (w[1], w[2])


@settings(max_examples=300, deadline=None)
@given(st.lists(frames, min_size=1, max_size=8), mutations)
def test_mutated_frames_never_crash_and_never_invent_frames(sent, ops):
    stream = mutate(b"".join(P.encode(m, s) for m, s in sent), ops)
    dec = P.StreamDecoder()
    got = dec.feed(stream)
    sent_wires = set(_wires(sent))
    invented = [w for w in _rewire(got) if w not in sent_wires]
    # a corrupted frame passes CRC-16 with probability 2**-16: at most one per example here;
    # test_undetected_error_rate_is_what_crc16_allows measures the rate itself
    assert len(invented) <= 1
    assert dec.frames_ok == len(got)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=300), st.lists(frames, min_size=1, max_size=5))
def test_resynchronises_after_garbage(garbage, sent):
    stream = garbage + b"\0" + b"".join(P.encode(m, s) for m, s in sent)
    got = P.StreamDecoder().feed(stream)
    assert _rewire(got[-len(sent):]) == _wires(sent)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.binary(min_size=1, max_size=3000).map(lambda b: b.replace(b"\0", b"\x01")), max_size=10),
       frames)
def test_buffer_stays_bounded_and_overlong_frame_is_one_bad_length(chunks, sent):
    total = sum(len(c) for c in chunks)
    dec = P.StreamDecoder()
    for chunk in chunks:
        assert dec.feed(chunk) == []
        assert len(dec._tail) <= P.MAX_ENCODED_SIZE  # what it keeps between calls
    got = dec.feed(b"\0" + P.encode(sent[0], sent[1]))
    assert _rewire(got) == _wires([sent])
    # the garbage is one long frame ended by that 0x00: too long -> one BAD_LENGTH, else
    # at most one other reject
    if total > P.MAX_ENCODED_SIZE:
        assert dec.rejected[P.Reject.BAD_LENGTH] == 1
    assert sum(dec.rejected.values()) == (1 if total else 0)


def test_single_bit_to_three_bit_errors_in_a_frame_are_always_detected():
    # CRC-16/CCITT has Hamming distance 4 at these lengths: every 1-3 bit error is caught
    rng = random.Random(7)
    msg = P.Telemetry(123456, -1000, 2000, 1.5, -2.5, 0.25, -0.5, P.Status.MOTORS_ENABLED, 9,
                      0, 0, 0, 0, 0, 0, 0, 0, 7400, 300)  # rx_* (bad_mac, replayed too), overruns
    frame = P.cobs_decode(P.encode(msg, 42)[:-1])
    nbits = 8 * len(frame)
    for _ in range(3000):
        corrupted = bytearray(frame)
        for bit in rng.sample(range(nbits), rng.randint(1, 3)):
            corrupted[bit // 8] ^= 1 << (bit % 8)
        dec = P.StreamDecoder()
        assert dec.feed(P.cobs_encode(corrupted) + b"\0") == []
        assert dec.rejected[P.Reject.BAD_CRC] == 1


def test_undetected_error_rate_is_what_crc16_allows():
    # random wire-level byte errors (these also break COBS structure); a CRC-16 lets about
    # 2**-16 of the corrupted frames through. 100k trials: expected ~1.5, Poisson P(>12) < 1e-8
    rng = random.Random(11)
    wires = [P.encode(P.Setpoint(rng.uniform(-30, 30), rng.uniform(-30, 30)), i % 256) for i in range(64)]
    sent = {w for w in wires}
    trials = invented = 0
    for _ in range(100_000):
        w = bytearray(rng.choice(wires))
        i = rng.randrange(len(w) - 1)
        w[i] = rng.randrange(1, 256)
        if bytes(w) in sent:
            continue
        trials += 1
        invented += len(P.StreamDecoder().feed(bytes(w)))
    assert trials > 90_000
    assert invented <= 12


def test_feed_accepts_bytearray_and_memoryview_and_empty():
    wire = P.encode(P.Ping(token=7), 3)
    dec = P.StreamDecoder()
    assert dec.feed(b"") == []
    assert dec.feed(bytearray(wire[:4])) == []
    got = dec.feed(memoryview(wire[4:]))
    assert got == [P.Frame(3, P.Ping(token=7))]


def test_decode_frame_reasons_and_messages():
    good = P.encode(P.Setpoint(1.0, 2.0), 5)[:-1]
    for seg, reason in [(b"", P.Reject.BAD_LENGTH), (b"\x09\x01", P.Reject.BAD_COBS),
                        (good[:-1] + bytes([good[-1] ^ 0x40 or 1]), P.Reject.BAD_CRC),
                        (good + b"\0", P.Reject.BAD_COBS), (b"\x01" * 80, P.Reject.BAD_LENGTH)]:
        try:
            P.decode_frame(seg)
        except P.FrameError as exc:
            assert exc.reason is reason, seg
            assert reason.name in str(exc)
        else:
            raise AssertionError(f"{seg!r} was accepted")


@settings(max_examples=400, deadline=None)
@given(st.one_of(st.binary(max_size=80), st.binary(min_size=40, max_size=60), frames.map(lambda f: P.encode(*f)[:-1])),
       st.integers(0, 10_000))
def test_decode_frame_matches_the_reference_on_any_bytes(seg, flip):
    if seg and flip % 3:
        b = bytearray(seg)
        b[flip % len(b)] ^= 1 << (flip % 8)  # may create a 0x00 inside: BAD_COBS
        seg = bytes(b)
    want = reference.reference_verdict(seg, P.PROTOCOL_VERSION, SIZES, P.MAX_ENCODED_SIZE)
    try:
        frame = P.decode_frame(seg)
    except P.FrameError as exc:
        assert exc.reason.name == want[0]
    else:
        assert want[0] == "FRAME" and (frame.msg.MSG_ID, frame.seq) == (want[1], want[2])


def test_feed_refuses_an_int_or_str_instead_of_reading_it_as_zeros():
    dec = P.StreamDecoder()
    for bad in (5, "abc"):
        try:
            dec.feed(bad)
        except TypeError as exc:
            assert "bytes-like" in str(exc)
        else:
            raise AssertionError(f"feed({bad!r}) was accepted")
    assert dec.rejected == dict.fromkeys(P.Reject, 0)


# ----------------------------------------------------------------------------- input and memory


@settings(max_examples=50, deadline=None)
@given(st.lists(frames, min_size=1, max_size=30), st.integers(1, 64))
def test_byte_at_a_time_and_odd_chunk_sizes_change_nothing(sent, step):
    stream = b"".join(P.encode(m, s) for m, s in sent)
    whole = P.StreamDecoder().feed(stream)
    dec = P.StreamDecoder()
    pieces = [f for k in range(0, len(stream), step) for f in dec.feed(stream[k:k + step])]
    assert pieces == whole == [P.Frame(s, P.decode_frame(P.encode(m, s)[:-1]).msg) for m, s in sent]
    assert dec.frames_ok == len(sent) and not any(dec.rejected.values())


def test_overlong_frame_is_one_bad_length_and_the_next_frame_still_decodes():
    dec = P.StreamDecoder()
    ping = P.encode(P.Ping(token=7), 3)
    got = dec.feed(b"\x01" * 10_000) + dec.feed(b"\x01" * 10_000 + b"\0" + ping)
    assert got == [P.Frame(3, P.Ping(token=7))]
    assert dec.rejected[P.Reject.BAD_LENGTH] == 1
    dec.feed(ping[:5])
    dec.reset()  # forgets the partial frame, keeps the counters
    assert dec.feed(ping[5:]) == [] and dec.rejected[P.Reject.BAD_COBS] + dec.rejected[P.Reject.BAD_LENGTH] == 2


@pytest.mark.parametrize("wrap", [bytes, bytearray, memoryview, list,
                                  lambda b: memoryview(bytes(x for c in b for x in (c, 0xAA)))[::2]],
                         ids=["bytes", "bytearray", "memoryview", "list", "strided"])
def test_feed_takes_any_bytes_like_input(wrap):
    data = P.encode(P.Pong(token=1, uptime_ms=2), 9)
    assert P.StreamDecoder().feed(wrap(data)) == [P.Frame(9, P.Pong(1, 2))]


@pytest.mark.parametrize("bad", [5, "abc", None, 1.5])
def test_feed_refuses_what_is_not_bytes(bad):
    with pytest.raises(TypeError):
        P.StreamDecoder().feed(bad)


def test_no_memory_is_kept_per_frame_or_per_reject():
    good = b"".join(P.encode(P.Telemetry(uptime_ms=i, enc_left=-i * 70_000, enc_right=i, speed_left=1.5,
                                         speed_right=-2.25, duty_left=0.5, duty_right=-0.5,
                                         status=P.Status.HANDSHAKE_DONE, last_setpoint_seq=i % 256,
                                         rx_bad_cobs=0, rx_bad_length=0, rx_bad_crc=0, rx_unknown_id=0,
                                         rx_bad_version=0, rx_bad_mac=0, rx_replayed=0,
                                         loop_overruns=0, battery_mv=7400,
                                         stack_free=300), i % 256) for i in range(500))
    config = P.encode(P.Config(kp=0.1, ki=1.0, kd=0.0, kff=0.05, max_wheel_speed=20.0, max_wheel_accel=100.0,
                               watchdog_ms=300, telemetry_hz=20), 1)
    reply = P.encode(P.ConfigReply(result=P.ConfigResult.OUT_OF_RANGE, field_index=3), 2)
    bad = bytes(b ^ 0x10 if i % 7 == 3 else b for i, b in enumerate(good))
    stream = good + config + reply + bad + b"\x05\x01\0" * 50
    dec = P.StreamDecoder()

    def cycle():
        for _ in range(20):
            dec.feed(stream)

    cycle()  # warm every cache first
    gc.collect()
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    cycle()
    gc.collect()
    grown = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    # 20 cycles of ~1,100 frames: keeping one object per frame would be > 500 kB
    assert grown < 20_000, f"{grown} bytes still allocated after decoding and dropping every frame"
    assert dec.rejected[P.Reject.BAD_CRC] > 0 and dec.frames_ok > 40 * 500
