"""The build cache shared by the firmware build and the PIL harness: one build per input
hash, outputs appear whole or not at all, and the hash sees every input."""
from __future__ import annotations

import threading
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.firmware import cache


def _listing(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir())


def test_a_file_is_built_once_then_taken_from_the_cache(tmp_path):
    calls = []

    def produce(tmp: Path) -> None:
        calls.append(tmp)
        tmp.write_bytes(b"library")

    out = tmp_path / "lib-abc.so"
    assert cache.build_once(out, produce) == out
    assert cache.build_once(out, produce) == out
    assert len(calls) == 1 and calls[0] != out
    assert out.read_bytes() == b"library"
    assert _listing(tmp_path) == ["lib-abc.so"]


def test_a_failed_build_leaves_neither_output_nor_temporary(tmp_path):
    def produce(tmp: Path) -> None:
        (tmp / "a.elf" if tmp.is_dir() else tmp).write_bytes(b"half")
        raise RuntimeError("compiler said no")

    for directory in (False, True):
        with pytest.raises(RuntimeError, match="compiler said no"):
            cache.build_once(tmp_path / f"out-{directory}", produce, directory=directory)
    assert _listing(tmp_path) == []


def test_a_directory_output_appears_with_all_its_files(tmp_path):
    def produce(tmp: Path) -> None:
        assert tmp.is_dir() and tmp.parent == tmp_path
        (tmp / "a.elf").write_bytes(b"elf")
        (tmp / "a.hex").write_bytes(b"hex")

    out = cache.build_once(tmp_path / "avr-1", produce, directory=True)
    assert _listing(out) == ["a.elf", "a.hex"]
    assert _listing(tmp_path) == ["avr-1"]


def test_concurrent_builders_of_one_directory_all_see_a_complete_output(tmp_path):
    start = threading.Barrier(4)
    results, errors = [], []

    def produce(tmp: Path) -> None:
        (tmp / "x.elf").write_bytes(b"elf")
        start.wait(timeout=10)          # every builder is mid-build before any renames
        (tmp / "x.hex").write_bytes(b"hex")

    def builder() -> None:
        try:
            results.append(cache.build_once(tmp_path / "avr-2", produce, directory=True))
        except Exception as exc:        # pragma: no cover - the assertion below shows it
            errors.append(exc)

    threads = [threading.Thread(target=builder) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert results == [tmp_path / "avr-2"] * 4
    assert _listing(tmp_path / "avr-2") == ["x.elf", "x.hex"]
    assert _listing(tmp_path) == ["avr-2"]


@settings(max_examples=60, deadline=None)
@given(content=st.binary(max_size=64), other=st.binary(max_size=64),
       extra=st.lists(st.text(max_size=8), max_size=3), more=st.text(min_size=1, max_size=8))
def test_the_source_hash_sees_every_input(tmp_path_factory, content, other, extra, more):
    root = tmp_path_factory.mktemp("src")
    f = root / "core" / "pid.cpp"
    f.parent.mkdir()
    f.write_bytes(content)
    base = cache.source_hash([f], root, *extra)
    assert len(base) == 16 and base == cache.source_hash([f], root, *extra)
    assert cache.source_hash([f], root, *extra, more) != base
    moved = root / "core" / "pid2.cpp"
    moved.write_bytes(content)
    assert cache.source_hash([moved], root, *extra) != base
    if other != content:
        f.write_bytes(other)
        assert cache.source_hash([f], root, *extra) != base


def test_cache_dir_follows_the_build_dir_variable(tmp_path, monkeypatch):
    monkeypatch.setenv("MITOTIANI_BUILD_DIR", str(tmp_path / "b"))
    assert cache.cache_dir("pil", Path("/nonexistent")) == tmp_path / "b" / "pil"
    assert cache.cache_dir("firmware", Path("/nonexistent"), env_is_dir=True) == tmp_path / "b"
    monkeypatch.delenv("MITOTIANI_BUILD_DIR")
    (tmp_path / "repo").mkdir()
    (tmp_path / "repo" / "pyproject.toml").write_text("")
    assert cache.cache_dir("pil", tmp_path / "repo") == tmp_path / "repo" / "build" / "pil"
    assert (tmp_path / "repo" / "build" / "pil").is_dir()
