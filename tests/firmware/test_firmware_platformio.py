"""platformio.ini: every env parses and every path it names exists; its sources and
flags come from firmware/build.toml, so the offline env (system avr-gcc, no PlatformIO
registry) builds byte for byte the image of the reference build."""
import configparser
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from mitotiani.firmware import FirmwareBuildError, build_avr, firmware_dir
from mitotiani.firmware import description

REPO = Path(__file__).resolve().parents[2]
INI = REPO / "platformio.ini"


def _read_ini() -> dict[str, dict[str, str]]:
    """platformio.ini with PlatformIO's [env] defaults, `extends` and ${section.option}
    references resolved (configparser's own interpolation uses another syntax)."""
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
        if name.startswith("env:") and raw.has_section("env"):
            section = {**dict(raw["env"]), **section}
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
    # the C++ standard is build.toml's, not atmelavr's default
    assert "-std=gnu++11" in nano["build_unflags"].split()
    assert "-std=gnu++14" in description.section("avr")["cxxflags"]


def test_every_env_takes_sources_and_flags_from_the_build_description(ini):
    envs = {name: s for name, s in ini.items() if name.startswith("env:")}
    assert set(envs) == {"env:nano", "env:uno", "env:nano_offline"}
    for name, section in envs.items():
        assert section["extra_scripts"] == "pre:firmware/platformio_build.py", name
        written_twice = {"build_flags", "build_src_filter", "board_build.mcu", "board_build.f_cpu"}
        assert not written_twice & set(section), f"[{name}] writes what build.toml says"
    script = (REPO / "firmware" / "platformio_build.py").read_text()
    assert '"build.toml"' in script


def test_every_named_path_exists(ini):
    assert (REPO / ini["platformio"]["src_dir"]) == firmware_dir()
    for name, section in ini.items():
        for script in section.get("extra_scripts", "").split():
            assert (REPO / script.split(":", 1)[-1]).is_file(), f"[{name}] {script} does not exist"
        platform = section.get("platform", "")
        if platform.startswith("file://"):
            local = REPO / platform.removeprefix("file://")
            assert (local / "platform.json").is_file() and (local / "builder" / "main.py").is_file()
    for pattern in description.section("avr")["sources"]:
        assert list(firmware_dir().glob(pattern)), f"build.toml [avr] {pattern} matches nothing"


def _sections(elf: Path, tmp: Path) -> dict[str, bytes]:
    """The bytes of every section that goes to the chip."""
    out = {}
    for name in (".text", ".data"):
        dump = tmp / f"{elf.stem}{name}"
        subprocess.run(["avr-objcopy", "-O", "binary", "-j", name, str(elf), str(dump)], check=True)
        out[name] = dump.read_bytes()
    return out


@pytest.mark.skipif(not shutil.which("avr-g++"), reason="gcc-avr is not installed")
def test_offline_env_builds_the_reference_image(tmp_path):
    from pio_offline import build_offline
    try:
        hexfile = build_offline()
    except FirmwareBuildError as exc:
        if "could not download the SCons" in str(exc):
            pytest.skip(f"no SCons wheel: {exc}")
        raise
    ref = build_avr(check_budget=False)
    assert hexfile.read_text() == ref.hex.read_text()
    elf = hexfile.with_suffix(".elf")
    pio, reference = (tmp_path / "pio", tmp_path / "reference")
    pio.mkdir(), reference.mkdir()
    ours = _sections(elf, pio)
    assert ours == _sections(ref.elf, reference)
    assert len(ours[".text"]) + len(ours[".data"]) == ref.flash_bytes
    out = subprocess.run(["avr-objdump", "-h", str(elf)], capture_output=True, text=True).stdout
    assert "elf32-avr" in out
