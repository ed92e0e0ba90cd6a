"""Shared helpers for the protocol tests: the reference wire implementation from the
generator, verdict recorders, hypothesis strategies for every message and the C++ builder.
(A uniquely named module: `from conftest import` would pick another directory's conftest
when several test folders are collected together.)"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

from hypothesis import strategies as st

from mitotiani import protocol as P

ROOT = Path(__file__).resolve().parents[2]
PROTOCOL_DIR = ROOT / "protocol"
CPP_DIR = PROTOCOL_DIR / "cpp"
HEADER_DIR = ROOT / "firmware" / "generated"
BUILD = ROOT / "build" / "protocol"
sys.path.insert(0, str(PROTOCOL_DIR))
from protogen import wire as reference  # noqa: E402  (the generator's reference implementation)

STRICT = ["-std=c++14", "-Wall", "-Wextra", "-Werror", "-Wconversion", "-Wshadow", "-pedantic"]
SIZES = {m.MSG_ID: m.PAYLOAD_SIZE for m in P.MESSAGES}


def load_vectors() -> dict:
    return json.loads((PROTOCOL_DIR / "vectors.json").read_text())


def reference_verdicts(stream: bytes) -> list[tuple]:
    return reference.reference_stream(stream, P.PROTOCOL_VERSION, SIZES, P.MAX_ENCODED_SIZE)


def python_verdicts(stream: bytes, cuts: list[int] = ()) -> list[tuple]:
    """Verdicts of the Python StreamDecoder, one per delimiter, recovered by feeding the stream
    in pieces that end at each 0x00 (extra `cuts` split it further: the chunking must not
    matter). Each verdict is ("FRAME", Frame) or (reason name,)."""
    dec = P.StreamDecoder()
    bounds = sorted({0, len(stream), *[c for c in cuts if 0 < c < len(stream)],
                     *[i + 1 for i, b in enumerate(stream) if b == 0]})
    out = []
    for a, b in zip(bounds, bounds[1:]):
        before = dict(dec.rejected)
        frames = dec.feed(stream[a:b])
        changed = [r for r in P.Reject if dec.rejected[r] != before[r]]
        assert len(frames) + sum(dec.rejected[r] - before[r] for r in changed) <= 1
        out += [("FRAME", f) for f in frames] + [(r.name,) for r in changed]
    assert dec.frames_ok == sum(1 for v in out if v[0] == "FRAME")
    return out


def cpp_available(compiler: str) -> bool:
    return shutil.which(compiler) is not None


def build(sources: list[Path], output: str, compiler: str, flags: list[str]) -> Path:
    """Compile into build/protocol/<output>. Built under a private name and renamed into
    place, so that test runs sharing the build folder never run a half-written binary."""
    BUILD.mkdir(parents=True, exist_ok=True)
    exe = BUILD / output
    tmp = BUILD / f".{output}.{os.getpid()}"
    cmd = [compiler, *flags, f"-I{HEADER_DIR}", f"-I{CPP_DIR}", *map(str, sources), "-o", str(tmp)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, f"{' '.join(cmd)}\n{res.stdout}\n{res.stderr}"
    os.replace(tmp, exe)
    return exe


# ----------------------------------------------------------------------------- strategies


def field_values(spec: P.FieldSpec, cls) -> st.SearchStrategy:
    """Every valid value of one field, as the host would pass it."""
    annotation = cls.__annotations__[spec.name]
    if spec.scale is not None:
        return st.floats(spec.min, spec.max, allow_nan=False)
    if spec.wire_type == "f32":
        return st.floats(spec.min, spec.max, allow_nan=False, width=32)
    if annotation == "Status":
        return st.integers(int(spec.min), int(spec.max)).map(P.Status)
    if annotation == "ConfigResult":
        return st.sampled_from(list(P.ConfigResult))
    return st.integers(int(spec.min), int(spec.max))


def messages_of(cls) -> st.SearchStrategy:
    return st.builds(cls, **{f.name: field_values(f, cls) for f in cls.FIELDS})


any_message = st.one_of([messages_of(c) for c in P.MESSAGES])
frames = st.tuples(any_message, st.integers(0, 255))


def close(got, want, spec: P.FieldSpec) -> bool:
    if spec.scale is not None:
        # The encoder rounds in float32 (value, 1/scale and their product: three roundings
        # of at most 2^-24 relative each), so half a step plus those is the bound.
        return abs(got - want) <= spec.scale / 2 + 3 * 2.0**-24 * max(1.0, abs(want))
    if isinstance(want, float) and math.isnan(want):
        return math.isnan(got)
    return got == want



# ----------------------------------------------------------------------------- stream damage

MUTATIONS = ("flip", "set", "insert", "delete", "truncate", "duplicate")


def mutate(stream: bytes, ops) -> bytes:
    """`stream` damaged by each (kind, pos, val) in turn, as a noisy link would: pos is taken
    modulo the current length (so any integer lands in the stream), val is a byte, a bit
    index (flip) or a run length (duplicate)."""
    b = bytearray(stream)
    for kind, pos, val in ops:
        if not b:
            break
        i = pos % len(b)
        if kind == "flip":
            b[i] ^= 1 << (val % 8)
        elif kind == "set":
            b[i] = val
        elif kind == "insert":
            b.insert(i, val)
        elif kind == "delete":
            del b[i]
        elif kind == "truncate":
            del b[i:]
        elif kind == "duplicate":  # repeat up to 49 bytes before i, as a retransmitted run
            b[i:i] = b[max(0, i - val % 50):i]
        else:
            raise ValueError(f"unknown stream mutation {kind!r}: use one of {', '.join(MUTATIONS)}")
    return bytes(b)


def mutations_of(kinds, *, max_pos: int, max_size: int, min_size: int = 0) -> st.SearchStrategy:
    """Lists of (kind, pos, val) for `mutate`, with kinds drawn from `kinds`."""
    assert set(kinds) <= set(MUTATIONS), kinds
    return st.lists(st.tuples(st.sampled_from(list(kinds)), st.integers(0, max_pos), st.integers(0, 255)),
                    min_size=min_size, max_size=max_size)
