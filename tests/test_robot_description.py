"""The robot description loader refuses what cannot be a robot and names the key."""
import math

import pytest

from mitotiani.robot import RobotDescriptionError, load_robot, parse_robot
import tomllib
from importlib import resources


def reference_dict():
    return tomllib.loads((resources.files("mitotiani.data") / "mitotiani_v1.toml").read_text())


def test_reference_robot_encoder_matches_paper():
    robot = load_robot()
    # The paper quotes ~937 counts per wheel revolution: 12 per motor rev through 78.125:1.
    assert robot.encoder.counts_per_wheel_rev == pytest.approx(937.5)
    assert robot.encoder.rad_per_count == pytest.approx(2 * math.pi / 937.5)




@pytest.mark.parametrize("section,key,value,fragment", [
    ("geometry", "wheel_radius_m", 0.0, "must be > 0"),
    ("geometry", "wheel_base_m", -1.0, "must be > 0"),
    ("pid", "kp", "fast", "expected a number"),
    ("link", "baud", True, "expected a number"),
    ("motor", "battery_internal_ohm", -0.1, "must be >= 0"),
    ("motor", "inductance_h", 0.0, "must be > 0"),
    ("tyre", "rolling_resistance", float("nan"), "must be >= 0"),
    ("tyre", "floor_friction", 0.0, "must be > 0"),
])
def test_bad_values_are_named(section, key, value, fragment):
    data = reference_dict()
    data[section][key] = value
    with pytest.raises(RobotDescriptionError, match=rf"{section}\.{key}: {fragment}"):
        parse_robot(data, "robot.toml")


def test_missing_and_unknown_keys():
    data = reference_dict()
    del data["encoder"]["gear_ratio"]
    with pytest.raises(RobotDescriptionError, match=r"encoder\.gear_ratio: missing"):
        parse_robot(data)
    data = reference_dict()
    data["motor"]["colour"] = 3
    with pytest.raises(RobotDescriptionError, match="unknown key"):
        parse_robot(data)


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(RobotDescriptionError, match="does not exist"):
        load_robot(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(RobotDescriptionError, match="not valid TOML"):
        load_robot(bad)
    with pytest.raises(RobotDescriptionError, match="no bundled robot"):
        load_robot("no_such_robot")


def test_load_by_path_round_trips(tmp_path):
    src = resources.files("mitotiani.data") / "mitotiani_v1.toml"
    path = tmp_path / "mine.toml"
    path.write_text(src.read_text().replace("wheel_radius_m = 0.0215", "wheel_radius_m = 0.03"))
    robot = load_robot(path)
    assert robot.geometry.wheel_radius_m == 0.03
    assert robot.source == str(path)


def test_tolerances_are_read_and_optional():
    robot = load_robot()
    assert robot.tolerances.distribution == "normal"
    assert robot.tolerances.back_emf_rel == pytest.approx(0.10)
    data = reference_dict()
    del data["tolerances"]
    exact = parse_robot(data)
    assert exact.tolerances.zero          # no table: the robot is built exactly as described
    assert exact.geometry == robot.geometry and exact.motor == robot.motor


@pytest.mark.parametrize("key,value,fragment", [
    ("distribution", "gaussian", "expected one of"),
    ("wheel_radius_m", -0.0001, "must be >= 0"),
    ("back_emf_rel", 1.5, "a fraction of the nominal value, must be < 1"),
    ("marker_offset_m", "3 mm", "expected a number"),
])
def test_bad_tolerances_are_named(key, value, fragment):
    data = reference_dict()
    data["tolerances"][key] = value
    with pytest.raises(RobotDescriptionError, match=rf"tolerances\.{key}: {fragment}"):
        parse_robot(data, "robot.toml")


def test_tolerances_need_every_key_and_know_theirs():
    data = reference_dict()
    del data["tolerances"]["wheel_base_m"]
    with pytest.raises(RobotDescriptionError, match=r"tolerances\.wheel_base_m: missing"):
        parse_robot(data)
    data = reference_dict()
    data["tolerances"]["tyre_colour"] = 1.0
    with pytest.raises(RobotDescriptionError, match="unknown key"):
        parse_robot(data)


def test_zero_tolerances_are_accepted():
    data = reference_dict()
    data["tolerances"] = {k: 0.0 for k in data["tolerances"] if k != "distribution"} | {"distribution": "uniform"}
    assert parse_robot(data).tolerances.zero
