"""Session fixtures of the protocol tests: the C++ programs, compiled once into build/protocol/."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from protocol_support import BUILD, CPP_DIR, STRICT, build, cpp_available, load_vectors


@pytest.fixture(scope="session")
def decode_stream_exe() -> Path:
    return build([CPP_DIR / "decode_stream.cpp"], "decode_stream", "g++", [*STRICT, "-O1"])


FUZZ_SECONDS = 20


@pytest.fixture(scope="session")
def fuzz_corpus() -> Path:
    """Run protocol/cpp/fuzz_decoder.cpp (libFuzzer + ASan + UBSan) for FUZZ_SECONDS, seeded
    from the vectors; fail on any crash. Returns the corpus dir (build/protocol/fuzz_corpus),
    which the differential test feeds to both decoders."""
    if not cpp_available("clang++-14"):
        pytest.skip("clang++-14 with libFuzzer not installed (clang-14, libclang-rt-14-dev)")
    exe = build([CPP_DIR / "fuzz_decoder.cpp"], "fuzz_decoder", "clang++-14",
                ["-std=c++14", "-g", "-O1", "-Wall", "-Wextra", "-Werror",
                 "-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=all"])
    corpus, seeds = BUILD / "fuzz_corpus", BUILD / "fuzz_seeds"
    corpus.mkdir(exist_ok=True)
    if sum(1 for _ in corpus.iterdir()) > 4000:  # it grows every run; start afresh now and then
        shutil.rmtree(corpus)
        corpus.mkdir()
    seeds.mkdir(exist_ok=True)
    vectors = load_vectors()
    for i, v in enumerate(vectors["valid"]):
        (seeds / f"valid_{i}").write_bytes(bytes.fromhex(v["wire"]))
    for i, v in enumerate(vectors["malformed"]):
        (seeds / f"malformed_{i}").write_bytes(bytes.fromhex(v["stream"]))
    res = subprocess.run([str(exe), f"-max_total_time={FUZZ_SECONDS}", "-max_len=512",
                          f"-artifact_prefix={BUILD}/fuzz_crash-", str(corpus), str(seeds)],
                         capture_output=True, text=True, timeout=FUZZ_SECONDS + 120)
    assert res.returncode == 0, res.stderr[-4000:]
    return corpus
