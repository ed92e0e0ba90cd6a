"""Run the libFuzzer target on the C++ stream decoder for a fixed time, seeded from the
vectors; any crash, sanitizer report or broken invariant fails the test."""
from __future__ import annotations


def test_fuzzer_finds_no_crash(fuzz_corpus):
    # the fuzz_corpus fixture (conftest.py) runs the fuzzer and asserts a clean exit
    assert any(fuzz_corpus.iterdir())
