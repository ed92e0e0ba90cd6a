"""The AVR image from CMake (firmware/cmake/avr-gcc.cmake): the same ELF sections as the
Makefile image that mitotiani.firmware.build_avr() makes, an Intel HEX, a size report,
and a build that fails when the image is over its budget."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from mitotiani.firmware import build_avr, firmware_dir

pytestmark = pytest.mark.skipif(not (shutil.which("avr-g++") and shutil.which("cmake")),
                                reason="gcc-avr or cmake is not installed (scripts/apt-packages.txt)")

TOOLCHAIN = firmware_dir() / "cmake" / "avr-gcc.cmake"


def cmake_avr(build: Path, *options: str) -> subprocess.CompletedProcess:
    subprocess.run(["cmake", "-S", str(firmware_dir()), "-B", str(build), f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}",
                    *options], check=True, capture_output=True, text=True)
    return subprocess.run(["cmake", "--build", str(build), "-j2"], capture_output=True, text=True)


def sections(elf: Path) -> dict[str, int]:
    out = subprocess.run(["avr-size", "-A", str(elf)], check=True, capture_output=True, text=True).stdout
    rows = (line.split() for line in out.splitlines())
    return {r[0]: int(r[1]) for r in rows if len(r) >= 2 and r[0] in (".text", ".data", ".bss", ".noinit")}


@pytest.fixture(scope="module")
def cmake_image(tmp_path_factory):
    build = tmp_path_factory.mktemp("avr-cmake")
    proc = cmake_avr(build)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return build, proc.stdout


def test_cmake_builds_elf_hex_and_size_report(cmake_image):
    build, log = cmake_image
    hex_lines = (build / "mitotiani.hex").read_text().splitlines()
    assert hex_lines[0].startswith(":") and hex_lines[-1] == ":00000001FF"  # Intel HEX end record
    budget = (build / "budget.txt").read_text()
    assert budget.startswith("flash ") and "/ 8192 B, static RAM" in budget and budget.strip() in log
    assert ".text" in (build / "size.txt").read_text()


def test_cmake_image_has_the_makefile_images_sections(cmake_image):
    build, _ = cmake_image
    ref = build_avr(check_budget=False)
    assert sections(build / "mitotiani.elf") == sections(ref.elf)
    s = sections(build / "mitotiani.elf")
    assert (s[".text"] + s[".data"], s[".data"] + s[".bss"] + s.get(".noinit", 0)) == (ref.flash_bytes, ref.ram_bytes)


def test_cmake_build_fails_over_budget(tmp_path, cmake_image):
    build, _ = cmake_image
    s = sections(build / "mitotiani.elf")
    proc = cmake_avr(tmp_path, f"-DMT_FLASH_BUDGET={s['.text'] + s['.data'] - 1}")
    assert proc.returncode != 0
    assert "OVER BUDGET" in proc.stdout + proc.stderr
    assert not (tmp_path / "mitotiani.elf").exists()  # no over-budget image is left behind
