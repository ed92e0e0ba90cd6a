"""The compiled stream decoder (mitotiani._protocol_ext: the firmware's C++ decoder wrapped
for CPython) against the pure-Python one: the same frames, values, value types and counters
on any stream cut anywhere; its input handling; no leaked references; the fallbacks."""
from __future__ import annotations

import gc
import os
import subprocess
import sys
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani import protocol as P
from protocol_decoders import PURE_PYTHON, compiled_decoder_or_skip
from protocol_support import HEADER_DIR, MUTATIONS, ROOT, frames, mutate, mutations_of


def test_the_compiled_decoder_is_built_and_is_the_default():
    if PURE_PYTHON:
        assert P.StreamDecoder is P.PythonStreamDecoder and P.DECODER == "python"
        return
    compiled = compiled_decoder_or_skip()
    assert P.StreamDecoder is compiled and P.DECODER == "compiled"
    from mitotiani import _protocol_ext
    assert _protocol_ext.FINGERPRINT == P.FINGERPRINT and _protocol_ext.PROTOCOL_VERSION == P.PROTOCOL_VERSION
    # a wrapper or header regenerated without the schema changing keeps the fingerprint: the
    # built module must still be newer than both, or it runs code that is no longer in the tree
    built = Path(_protocol_ext.__file__).stat().st_mtime
    for source in (ROOT / "host" / "mitotiani" / "_protocol_ext.cpp", HEADER_DIR / "mitotiani_protocol.h"):
        assert source.stat().st_mtime <= built, f"{source.name} changed after the decoder was built: pip install -e ."


def _canonical(frame_list):
    """Frames as comparable values that also keep each value's type (Status vs int, float)."""
    return [(f.seq, type(f.msg), tuple((type(v), v) for v in f.msg)) for f in frame_list]


def _run(cls, chunks):
    dec = cls()
    out = []
    for chunk in chunks:
        out.append((_canonical(dec.feed(chunk)), dict(dec.rejected), dec.frames_ok))
    return out


def _chunks(stream: bytes, cuts: list[int]) -> list[bytes]:
    bounds = sorted({0, len(stream), *[c % (len(stream) + 1) for c in cuts]})
    return [stream[a:b] for a, b in zip(bounds, bounds[1:])]


noisy_streams = st.tuples(
    st.lists(st.one_of(frames.map(lambda f: P.encode(*f)), st.binary(max_size=60), st.just(b"\0")), max_size=16),
    mutations_of(MUTATIONS, max_pos=2000, max_size=6),
).map(lambda t: mutate(b"".join(t[0]), t[1]))


@settings(max_examples=300, deadline=None)
@given(noisy_streams, st.lists(st.integers(0, 4000), max_size=12))
def test_same_frames_values_and_counters_as_the_python_decoder_after_every_chunk(stream, cuts):
    compiled = compiled_decoder_or_skip()
    chunks = _chunks(stream, cuts)
    assert _run(compiled, chunks) == _run(P.PythonStreamDecoder, chunks)


@settings(max_examples=50, deadline=None)
@given(st.lists(frames, min_size=1, max_size=30), st.integers(1, 64))
def test_byte_at_a_time_and_odd_chunk_sizes_change_nothing(sent, step):
    compiled = compiled_decoder_or_skip()
    stream = b"".join(P.encode(m, s) for m, s in sent)
    whole = compiled().feed(stream)
    dec = compiled()
    pieces = [f for k in range(0, len(stream), step) for f in dec.feed(stream[k:k + step])]
    assert pieces == whole == [P.Frame(s, P.decode_frame(P.encode(m, s)[:-1]).msg) for m, s in sent]
    assert dec.frames_ok == len(sent) and not any(dec.rejected.values())


def _valid_defaults(cls) -> dict:
    return {f.name: (P.Status(0) if f.name == "status" else P.ConfigResult.ACCEPTED if f.name == "result"
                     else max(f.min, min(f.max, 0))) for f in cls.FIELDS}


@pytest.mark.parametrize("cls, spec", [(c, f) for c in P.MESSAGES for f in c.FIELDS if f.scale is not None],
                         ids=lambda x: getattr(x, "NAME", getattr(x, "name", "")))
def test_every_raw_value_of_a_fixed_point_field_becomes_the_same_float(cls, spec):
    # exhaustive over the field's valid wire integers: float rounding differs for a few values
    # only (raw * 0.001 != raw / 1000 for one raw value in seven), too few for random draws
    compiled = compiled_decoder_or_skip()
    inv = round(1 / spec.scale)
    lo, hi = round(spec.min * inv), round(spec.max * inv)
    base = _valid_defaults(cls)
    stream = b"".join(P.encode(cls(**{**base, spec.name: raw / inv})) for raw in range(lo, hi + 1))
    got, want = compiled().feed(stream), P.PythonStreamDecoder().feed(stream)
    assert len(got) == hi - lo + 1
    assert [getattr(f.msg, spec.name) for f in got] == [getattr(f.msg, spec.name) for f in want]


def test_overlong_frame_is_one_bad_length_and_the_next_frame_still_decodes():
    compiled = compiled_decoder_or_skip()
    dec = compiled()
    ping = P.encode(P.Ping(token=7), 3)
    got = dec.feed(b"\x01" * 10_000) + dec.feed(b"\x01" * 10_000 + b"\0" + ping)
    assert got == [P.Frame(3, P.Ping(token=7))]
    assert dec.rejected[P.Reject.BAD_LENGTH] == 1
    dec.feed(ping[:5])
    dec.reset()  # forgets the partial frame, keeps the counters
    assert dec.feed(ping[5:]) == [] and dec.rejected[P.Reject.BAD_COBS] + dec.rejected[P.Reject.BAD_LENGTH] == 2


@pytest.mark.parametrize("wrap", [bytes, bytearray, memoryview, list, lambda b: memoryview(bytes(x for c in b for x in (c, 0xAA)))[::2]],
                         ids=["bytes", "bytearray", "memoryview", "list", "strided"])
def test_feed_takes_what_the_python_decoder_takes(wrap):
    compiled = compiled_decoder_or_skip()
    data = P.encode(P.Pong(token=1, uptime_ms=2), 9)
    assert compiled().feed(wrap(data)) == P.PythonStreamDecoder().feed(wrap(data)) == [P.Frame(9, P.Pong(1, 2))]


@pytest.mark.parametrize("bad", [5, "abc", None, 1.5])
def test_feed_refuses_what_is_not_bytes_as_the_python_decoder_does(bad):
    compiled = compiled_decoder_or_skip()
    with pytest.raises(TypeError) as py_err:
        P.PythonStreamDecoder().feed(bad)
    with pytest.raises(TypeError) as c_err:
        compiled().feed(bad)
    if isinstance(bad, (int, str)):
        assert str(c_err.value) == str(py_err.value)
    with pytest.raises(TypeError, match="no arguments"):
        compiled(1)
    with pytest.raises(AttributeError):
        compiled().rejected = {}  # the counters dict is the decoder's own


def test_no_reference_is_leaked_per_frame_or_per_reject():
    compiled = compiled_decoder_or_skip()
    good = b"".join(P.encode(P.Telemetry(uptime_ms=i, enc_left=-i * 70_000, enc_right=i, speed_left=1.5,
                                         speed_right=-2.25, duty_left=0.5, duty_right=-0.5,
                                         status=P.Status.HANDSHAKE_DONE, last_setpoint_seq=i % 256,
                                         rx_bad_cobs=0, rx_bad_length=0, rx_bad_crc=0, rx_unknown_id=0,
                                         rx_bad_version=0, loop_overruns=0, battery_mv=7400,
                                         stack_free=300), i % 256) for i in range(500))
    config = P.encode(P.Config(kp=0.1, ki=1.0, kd=0.0, kff=0.05, max_wheel_speed=20.0, max_wheel_accel=100.0,
                               watchdog_ms=300, telemetry_hz=20), 1)
    reply = P.encode(P.ConfigReply(result=P.ConfigResult.OUT_OF_RANGE, field_index=3), 2)
    bad = bytes(b ^ 0x10 if i % 7 == 3 else b for i, b in enumerate(good))
    stream = good + config + reply + bad + b"\x05\x01\0" * 50
    dec = compiled()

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
    # 20 cycles of ~1,100 frames: a leak of one object per frame would be > 500 kB
    assert grown < 20_000, f"{grown} bytes still allocated after decoding and dropping every frame"
    assert dec.rejected[P.Reject.BAD_CRC] > 0 and dec.frames_ok > 40 * 500


def test_a_stale_extension_is_not_used_and_says_how_to_rebuild(monkeypatch):
    compiled_decoder_or_skip()
    from mitotiani import _protocol_ext
    monkeypatch.setattr(_protocol_ext, "FINGERPRINT", P.FINGERPRINT ^ 1)
    with pytest.warns(RuntimeWarning, match=r"pip install -e \."):
        assert P._compiled_decoder() is None


def test_bind_refuses_types_it_cannot_build_and_keeps_working():
    compiled = compiled_decoder_or_skip()
    from mitotiani import _protocol_ext

    class WithDict(tuple):
        pass

    args = (P._STATUS_CACHE, P._STATUS_VALUE, P._CONFIG_RESULT_BY_VALUE)
    with pytest.raises(TypeError, match="Frame"):
        _protocol_ext.bind(WithDict, P.MESSAGE_BY_ID, tuple(P.Reject), *args)
    with pytest.raises(KeyError):
        _protocol_ext.bind(P.Frame, {}, tuple(P.Reject), *args)
    with pytest.raises(ValueError, match="Reject"):
        _protocol_ext.bind(P.Frame, P.MESSAGE_BY_ID, tuple(reversed(P.Reject)), *args)
    assert compiled().feed(P.encode(P.Stop(), 4)) == [P.Frame(4, P.Stop())]


def test_mitotiani_pure_python_switches_the_compiled_decoder_off():
    code = "from mitotiani import protocol as P; print(P.DECODER, P.StreamDecoder.__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "MITOTIANI_PURE_PYTHON": "1"}).stdout.split()
    assert out == ["python", "PythonStreamDecoder"]


@pytest.mark.parametrize("compiler", ["g++", "clang++-14"])
def test_the_generated_wrapper_compiles_without_warnings(compiler):
    import shutil
    import sysconfig

    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} not installed")
    cmd = [compiler, "-std=c++14", "-Wall", "-Wextra", "-Werror", "-Wshadow", "-fsyntax-only",
           f"-I{sysconfig.get_paths()['include']}", f"-I{HEADER_DIR}", str(ROOT / "host" / "mitotiani" / "_protocol_ext.cpp")]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
