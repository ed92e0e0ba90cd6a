"""The generated C++ header: the shared vectors pass with g++ and clang++ under strict
warnings, and the header builds for the ATmega328P with avr-g++ -std=gnu++14 -Os."""
from __future__ import annotations

import subprocess

import pytest

from protocol_support import CPP_DIR, STRICT, build, cpp_available


@pytest.mark.parametrize("compiler", ["g++", "clang++-14"])
def test_vectors_pass_in_cpp(compiler):
    if not cpp_available(compiler):
        pytest.skip(f"{compiler} not installed (scripts/apt-packages.txt lists it)")
    exe = build([CPP_DIR / "test_vectors.cpp"], f"test_vectors_{compiler}", compiler, [*STRICT, "-O2"])
    res = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert " 0 failures" in res.stdout


def test_vectors_pass_under_sanitizers():
    if not cpp_available("clang++-14"):
        pytest.skip("clang++-14 not installed")
    exe = build([CPP_DIR / "test_vectors.cpp"], "test_vectors_asan", "clang++-14",
                [*STRICT, "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"])
    res = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr


def test_header_builds_for_the_atmega328p():
    if not cpp_available("avr-g++"):
        pytest.skip("avr-g++ not installed (gcc-avr in scripts/apt-packages.txt)")
    elf = build([CPP_DIR / "avr_size_check.cpp"], "avr_size_check.elf", "avr-g++",
                ["-std=gnu++14", "-Os", "-mmcu=atmega328p", "-Wall", "-Wextra", "-Werror"])
    size = subprocess.run(["avr-size", str(elf)], capture_output=True, text=True, check=True)
    text, data, bss = (int(x) for x in size.stdout.splitlines()[1].split()[:3])
    # the firmware's whole budget is 8 KB flash / 512 B static RAM; the protocol must leave
    # most of it to the rest
    assert text + data < 4096, size.stdout
    assert data + bss < 160, size.stdout
