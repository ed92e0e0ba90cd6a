"""platformio.ini: every env parses and every path it names exists; the offline env
builds the same image as the Makefile with the system avr-gcc (no PlatformIO registry)."""
import configparser
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from mitotiani.firmware import FirmwareBuildError, build_avr
from mitotiani.firmware.build import elf_sizes

REPO = Path(__file__).resolve().parents[2]
INI = REPO / "platformio.ini"


def _read_ini() -> dict[str, dict[str, str]]:
    """platformio.ini with PlatformIO's ${section.option} references and `extends`
    resolved (configparser's own interpolation uses another syntax)."""
    raw = configparser.ConfigParser(interpolation=None)
    raw.read(INI)

    def resolve(value: str, depth: int = 0) -> str:
        assert depth < 10, f"reference loop in {value!r}"
        return re.sub(r"\$\{([^.}]+)\.([^}]+)\}",
                      lambda m: resolve(raw[m.group(1)][m.group(2)], depth + 1), value)

    out: dict[str, dict[str, str]] = {}
    for name in raw.sections():
        section = dict(raw[name])
        parent = section.pop("extends", None)
        if parent:
            section = {**dict(raw[parent.strip()]), **section}
        out[name] = {k: resolve(v) for k, v in section.items()}
    return out


@pytest.fixture(scope="module")
def ini():
    return _read_ini()


def test_real_board_env_targets_the_nano_bootloader(ini):
    nano = ini["env:nano"]
    assert nano["platform"] == "atmelavr"
    assert nano["board"] == "nanoatmega328new"
    assert nano["upload_protocol"] == "arduino" and nano["upload_speed"] == "115200"
    assert "framework" not in nano  # bare metal on avr-libc
    assert "-std=gnu++14" in nano["build_flags"]


def test_every_named_path_exists(ini):
    src = REPO / ini["platformio"]["src_dir"]
    assert src.is_dir()
    for name, section in ini.items():
        for pattern in re.findall(r"\+<([^>]+)>", section.get("build_src_filter", "")):
            assert list(src.glob(pattern)), f"[{name}] build_src_filter +<{pattern}> matches nothing"
        for key in ("test_dir",):
            if key in section:
                assert (REPO / section[key]).is_dir(), f"[{name}] {key} = {section[key]} does not exist"
        platform = section.get("platform", "")
        if platform.startswith("file://"):
            local = REPO / platform.removeprefix("file://")
            assert (local / "platform.json").is_file() and (local / "builder" / "main.py").is_file()
        for flag in re.findall(r"-I(\S+)", section.get("build_flags", "")):
            assert (REPO / flag).is_dir(), f"[{name}] include dir {flag} does not exist"


def test_avr_sources_are_the_makefiles(ini):
    src = REPO / ini["platformio"]["src_dir"]
    pio = {p.name for pattern in re.findall(r"\+<([^>]+)>", ini["avr_common"]["build_src_filter"])
           for p in src.glob(pattern)}
    avr = REPO / "firmware" / "targets" / "avr"
    make = {p.name for p in [*avr.glob("*.cpp"), *avr.glob("*.S")]}
    assert pio == make


def test_native_env_has_a_suite_per_unit_test(ini):
    suites = {p.name for p in (REPO / ini["env:native"]["test_dir"]).iterdir() if p.is_dir()}
    unit = {p.stem for p in (REPO / "firmware" / "tests").glob("test_*.cpp")}
    assert suites == unit, "firmware/pio-test/ must have one folder per firmware/tests/test_*.cpp"


@pytest.mark.skipif(not shutil.which("avr-g++"), reason="gcc-avr is not installed")
def test_offline_env_builds_the_same_image():
    from mitotiani.firmware.pio_offline import build_offline
    try:
        hexfile = build_offline()
    except FirmwareBuildError as exc:
        if "could not download the SCons" in str(exc):
            pytest.skip(f"no SCons wheel: {exc}")
        raise
    elf = hexfile.with_suffix(".elf")
    ref = build_avr(check_budget=False, extra_defines=())
    pio_flash, pio_ram = elf_sizes(elf)
    # Same sources and flags; only the robot-id define differs (0 in both).
    assert abs(pio_flash - ref.flash_bytes) <= 64, (pio_flash, ref.flash_bytes)
    assert pio_ram == ref.ram_bytes
    out = subprocess.run(["avr-objdump", "-h", str(elf)], capture_output=True, text=True).stdout
    assert "elf32-avr" in out
