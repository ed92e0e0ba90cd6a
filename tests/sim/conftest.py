import copy
import tomllib
from importlib import resources

import pytest

from mitotiani.robot import load_robot, parse_robot


@pytest.fixture(scope="session")
def robot():
    return load_robot()


def robot_with(**motor):
    """The reference robot with some [motor] values replaced."""
    data = tomllib.loads((resources.files("mitotiani.data") / "mitotiani_v1.toml").read_text())
    data = copy.deepcopy(data)
    data["motor"].update(motor)
    return parse_robot(data, "test")
