"""The ATmega328P image: builds with avr-gcc, and its size against the budgets."""
import shutil
import subprocess
import sys

import pytest

from mitotiani.firmware import AVR_FLASH_BUDGET, AVR_RAM_BUDGET, FirmwareBuildError, build_avr
from mitotiani.firmware.build import elf_sizes, enforce_budget

pytestmark = pytest.mark.skipif(not shutil.which("avr-g++"), reason="gcc-avr is not installed")


@pytest.fixture(scope="module")
def image():
    return build_avr(check_budget=False)


def test_image_has_elf_and_intel_hex(image):
    assert image.elf.read_bytes()[:4] == b"\x7fELF"
    lines = image.hex.read_text().splitlines()
    assert lines[0].startswith(":") and lines[-1] == ":00000001FF"


def test_image_fits_the_static_ram_budget(image):
    assert image.ram_bytes <= AVR_RAM_BUDGET, f"{image.ram_bytes} B of static RAM"


def test_image_fits_the_flash_budget(image):
    assert image.flash_bytes <= AVR_FLASH_BUDGET, f"{image.flash_bytes} B of flash"


def test_image_links_no_float_library(image):
    """The budget holds because the firmware does no float arithmetic: the protocol's raw
    messages and integer gain conversion (core/f32_fixed.h). Any soft-float routine is
    ~1.2 KB of library that 8 KB cannot carry."""
    out = subprocess.run(["avr-nm", str(image.elf)], capture_output=True, text=True, check=True).stdout
    names = {line.split()[-1] for line in out.splitlines() if line.strip()}
    soft_float = sorted(n for n in names if n.endswith(("sf3", "sf3x", "sfsi", "sisf", "sf2")) or n.startswith("__fp_"))
    assert not soft_float, f"soft-float routines linked: {soft_float}"


def test_image_fits_the_chip_under_its_bootloader(image):
    assert image.flash_bytes <= 32256  # 32 KB minus Optiboot's 512 B


def test_sizes_agree_with_avr_size(image):
    out = subprocess.run(["avr-size", "-A", str(image.elf)], capture_output=True, text=True).stdout
    sections = {l.split()[0]: int(l.split()[1]) for l in out.splitlines() if l.startswith(".")}
    assert image.flash_bytes == sections[".text"] + sections.get(".data", 0)
    assert elf_sizes(image.elf) == (image.flash_bytes, image.ram_bytes)


def test_budget_check_follows_the_image_size(image):
    if image.flash_bytes <= AVR_FLASH_BUDGET and image.ram_bytes <= AVR_RAM_BUDGET:
        assert build_avr(check_budget=True).flash_bytes == image.flash_bytes
    else:
        with pytest.raises(FirmwareBuildError, match="over budget"):
            build_avr(check_budget=True)


def _firmware_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mitotiani.firmware", *args], capture_output=True, text=True)


def test_command_line_build_prints_the_image_and_its_size(image):
    """`python -m mitotiani.firmware` (what users run without PlatformIO)."""
    proc = _firmware_cli()
    assert proc.returncode == 0, proc.stderr
    elf, hexfile, summary = proc.stdout.splitlines()
    assert elf.endswith(".elf") and hexfile.endswith(".hex")
    assert summary == f"flash {image.flash_bytes} / 8192 B, static RAM {image.ram_bytes} / 512 B"


def test_command_line_build_fails_when_over_budget(image):
    """The plain command-line build (what CI and users run) enforces the budget too."""
    proc = _firmware_cli("--flash-budget", str(image.flash_bytes - 1))
    assert proc.returncode != 0 and "over budget" in proc.stdout + proc.stderr
    with pytest.raises(FirmwareBuildError, match="over budget"):
        enforce_budget(image, ram_budget=image.ram_bytes - 1)


def test_baud_is_configurable_at_build_time():
    a = build_avr(baud=57600, check_budget=False)
    b = build_avr(check_budget=False)
    assert a.hex != b.hex and a.hex.read_text() != b.hex.read_text()
