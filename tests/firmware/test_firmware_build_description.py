"""firmware/build.toml, the one description of the firmware's builds: every pattern
names files, every firmware source is an input of the cache key, and the package
imports (and says what is missing) without a firmware tree."""
import os
import subprocess
import sys

from mitotiani.firmware import description, firmware_dir

SECTIONS = ("avr", "tick_bench", "sil", "unit_tests", "fuzz")


def test_every_section_names_existing_sources():
    for name in SECTIONS:
        assert description.sources(name), name
    avr = firmware_dir() / "targets" / "avr"
    assert set(description.sources("avr")) == {*avr.glob("*.cpp"), *avr.glob("*.S")}
    assert set(description.sources("unit_tests")) == set((firmware_dir() / "tests").glob("test_*.cpp"))


def test_the_cache_key_sees_the_description_and_every_source():
    inputs = set(description.inputs())
    assert firmware_dir() / "build.toml" in inputs
    for name in SECTIONS:
        assert set(description.sources(name)) <= inputs, name
    assert {p for p in inputs if p.suffix == ".h"} >= set((firmware_dir() / "core").glob("*.h"))


def test_without_a_firmware_tree_import_works_and_a_build_says_why(tmp_path):
    code = ("from mitotiani.firmware import FirmwareBuildError, build_sil\n"
            "try:\n    build_sil()\nexcept FirmwareBuildError as exc:\n    print(exc)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=dict(os.environ, MITOTIANI_FIRMWARE_DIR=str(tmp_path)))
    assert proc.returncode == 0, proc.stderr
    assert "firmware sources not found" in proc.stdout and "MITOTIANI_FIRMWARE_DIR" in proc.stdout
