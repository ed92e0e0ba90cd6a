"""The firmware's power-up configuration is generated from the robot description."""
import math

from mitotiani.firmware import defaults
from mitotiani.robot import load_robot


def test_robot_defaults_header_is_current():
    robot = load_robot()
    assert defaults.header_path().read_text() == defaults.render(robot), (
        "firmware/core/robot_defaults.h is stale: run python -m mitotiani.firmware.defaults")


def test_encoder_scale_matches_the_robot_description():
    robot = load_robot()
    text = defaults.render(robot)
    line = next(l for l in text.splitlines() if "kMradUsPerCount" in l)
    value = int(line.split("=")[1].split("UL")[0])
    assert math.isclose(value * 1e-9, robot.encoder.rad_per_count, rel_tol=1e-6)
    assert robot.encoder.counts_per_wheel_rev == 937.5  # 12 x4 counts per motor rev x 78.125


def test_check_mode_reports_a_stale_header(tmp_path, monkeypatch):
    stale = tmp_path / "robot_defaults.h"
    stale.write_text("// old\n")
    monkeypatch.setattr(defaults, "header_path", lambda: stale)
    assert defaults.main(["--check"]) == 1
    assert defaults.main([]) == 0
    assert defaults.main(["--check"]) == 0
