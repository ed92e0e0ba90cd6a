"""The C++ unit tests of the firmware core (GoogleTest), built by the reference build
from build.toml [unit_tests], one program per firmware/tests/test_*.cpp."""
import subprocess

import pytest

from mitotiani.firmware import firmware_dir
from mitotiani.firmware.unit_tests import build_unit_tests

SUITES = sorted(p.stem for p in (firmware_dir() / "tests").glob("test_*.cpp"))


@pytest.fixture(scope="module")
def programs():
    return {p.name: p for p in build_unit_tests()}


def test_every_area_has_its_test_program(programs):
    # Every area the issue names has its test binary.
    for name in ("test_quadrature", "test_speed_estimator", "test_pid", "test_setpoint_shaper",
                 "test_periodic_task", "test_drive", "test_command_link"):
        assert name in programs, f"{name} was not built"
    assert sorted(programs) == SUITES


@pytest.mark.parametrize("name", SUITES)
def test_core_unit_tests_pass(programs, name):
    proc = subprocess.run([str(programs[name])], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-6000:] + proc.stderr[-2000:]
    assert "[  PASSED  ]" in proc.stdout
