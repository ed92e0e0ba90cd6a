"""The C++ decoder (protocol/cpp/decode_stream.cpp) and the Python one give the same verdict
for every delimiter, the same frames and the same field values, on hypothesis-made streams
and on the libFuzzer corpus."""
from __future__ import annotations

import math
import subprocess
from pathlib import Path

from hypothesis import given, settings, strategies as st

from protocol_support import frames, python_verdicts, reference_verdicts
from mitotiani import protocol as P


def cpp_verdicts(exe: Path, stream: bytes) -> list[tuple]:
    res = subprocess.run([str(exe)], input=stream, capture_output=True, timeout=30)
    assert res.returncode == 0, res.stderr
    out = []
    for line in res.stdout.decode().splitlines():
        kind, *rest = line.split()
        if kind == "REJECT":
            out.append((rest[0],))
        else:
            msg_id, seq, _flags, payload, *fields = rest
            values = dict(f.split("=", 1) for f in fields)
            out.append(("FRAME", int(msg_id), int(seq), b"" if payload == "-" else bytes.fromhex(payload), values))
    return out


def assert_same(exe: Path, stream: bytes) -> None:
    cpp = cpp_verdicts(exe, stream)
    py = python_verdicts(stream)
    ref = reference_verdicts(stream)
    assert [v[0] for v in cpp] == [v[0] for v in py] == [v[0] for v in ref]
    for c, p, r in zip(cpp, py, ref):
        if c[0] != "FRAME":
            continue
        frame = p[1]
        assert (c[1], c[2], c[3]) == (r[1], r[2], r[3])
        assert (frame.msg.MSG_ID, frame.seq) == (c[1], c[2])
        for spec in type(frame.msg).FIELDS:
            got, want = float(c[4][spec.name]), float(getattr(frame.msg, spec.name))
            if math.isnan(want):
                assert math.isnan(got)
            else:  # C++ prints 9 significant digits of a float32
                assert math.isclose(got, want, rel_tol=1e-6, abs_tol=1e-30), spec.name


def _flip(stream: bytes, flips: list[int]) -> bytes:
    b = bytearray(stream)
    for f in flips:
        if b:
            b[f % len(b)] ^= 1 << (f % 7)
    return bytes(b)


mixed = st.lists(st.one_of(
    frames.map(lambda f: P.encode(*f)),
    st.binary(max_size=60),
    st.just(b"\0"),
    st.binary(min_size=40, max_size=120).map(lambda b: b.replace(b"\0", b"\x07")),
), max_size=12).map(b"".join)


@settings(max_examples=150, deadline=None)
@given(mixed, st.lists(st.integers(0, 10_000), max_size=4))
def test_cpp_and_python_agree_on_generated_streams(decode_stream_exe, stream, flips):
    assert_same(decode_stream_exe, _flip(stream, flips))


def test_cpp_and_python_agree_on_the_fuzzer_corpus(decode_stream_exe, fuzz_corpus):
    files = sorted(p for p in fuzz_corpus.iterdir() if p.is_file())
    assert files, "the fuzzer left an empty corpus"
    # one process for the whole corpus; a 0x00 between inputs keeps their verdicts apart
    stream = b"".join(p.read_bytes() + b"\0" for p in files)
    assert_same(decode_stream_exe, stream)
