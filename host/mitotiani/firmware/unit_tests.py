"""The C++ test programs of the firmware core, from build.toml like the robot image:
the GoogleTest unit tests ([unit_tests], one program per source) and the libFuzzer
command-link fuzzer ([fuzz], clang with ASan/UBSan). Cached like every firmware build."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from . import cache, description
from .build import cache_dir, require, run, run_all, source_key
from .description import FirmwareBuildError, firmware_dir


def _flags(name: str) -> list[str]:
    # -I firmware/: the tests include "core/pid.h", "targets/sil/sil_hal.h", ...
    return [*description.section("host")["cxxflags"], *description.section(name)["flags"],
            f"-I{firmware_dir()}"]


def build_unit_tests(compiler: str | None = None) -> list[Path]:
    """One GoogleTest program per firmware/tests/test_*.cpp (needs libgtest-dev)."""
    cxx = compiler or os.environ.get("CXX") or "g++"
    require(cxx, "g++")
    flags, libs = _flags("unit_tests"), description.section("unit_tests")["libs"]
    sources = description.sources("unit_tests")
    out = cache_dir() / f"unit-tests-{source_key(cxx, *flags, *libs)}"
    cache.build_once(out, lambda tmp: run_all(
        [[cxx, *flags, str(src), "-o", str(tmp / src.stem), *libs] for src in sources],
        "building the C++ unit tests (GoogleTest: Debian package libgtest-dev)"), directory=True)
    return [out / src.stem for src in sources]


def find_clang() -> str:
    clang = shutil.which("clang++-14") or shutil.which("clang++")
    if not clang:
        raise FirmwareBuildError("clang++ with libFuzzer not found; install the Debian packages "
                                 "clang-14 and libclang-rt-14-dev (scripts/apt-packages.txt)")
    return clang


def build_fuzzer(compiler: str | None = None) -> Path:
    """The command-link fuzzer program (libFuzzer needs clang)."""
    clang = compiler or find_clang()
    flags = _flags("fuzz")
    (source,) = description.sources("fuzz")
    out = cache_dir() / f"{source.stem}-{source_key(clang, *flags)}"
    return cache.build_once(out, lambda tmp: run([clang, *flags, str(source), "-o", str(tmp)],
                                                 "building the fuzzer"))
