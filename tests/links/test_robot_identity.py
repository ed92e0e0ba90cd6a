"""Each robot name is bound to its id (the marker id, flashed as the firmware's robot id):
a robot answering on another robot's port, or two robots given one port, is refused before
anything moves, naming both robots."""
from __future__ import annotations

import numpy as np
import pytest

from mitotiani.links import FleetError, LinkManager, LinkState, RobotEntry
from mitotiani.robot import load_robot

world_mod = pytest.importorskip("mitotiani_sim.world")


def make_world(**kw):
    from mitotiani.firmware.build import FirmwareBuildError
    try:
        return world_mod.World(**kw)
    except FirmwareBuildError as exc:  # the firmware is built from source on first use
        pytest.skip(f"SIL firmware library does not build: {str(exc).splitlines()[0]}")


def two_robots():
    return make_world(initial_poses=[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]], names=["r1", "r2"],
                      robot_ids=[1, 2], seed=1)


def test_swapped_ports_are_refused_naming_both_robots():
    desc = load_robot()
    with two_robots() as world:
        fleet = LinkManager([RobotEntry("r1", "sim://r2", 1, desc), RobotEntry("r2", "sim://r1", 2, desc)],
                            clock=world.now)
        with pytest.raises(FleetError) as info:
            fleet.connect_all(step=lambda: world.advance(0.01))
        text = str(info.value)
        assert "r1 at sim://r2" in text and "r2 at sim://r1" in text
        assert "robot id 2" in text and "robot id 1" in text and "swapped" in text
        assert all(link.state == LinkState.FAILED for link in fleet.links)
        fleet.send_wheel_speeds(np.full((2, 2), 5.0))   # refused links send nothing
        world.advance(0.5)
        assert np.abs(world.wheel_speeds()).max() < 1e-6
        fleet.close()


def test_a_robot_with_an_id_no_robot_has_is_refused_with_what_to_do():
    desc = load_robot()
    with two_robots() as world:
        fleet = LinkManager([RobotEntry("r1", "sim://r1", 1, desc), RobotEntry("r2", "sim://r2", 7, desc)],
                            clock=world.now)
        with pytest.raises(FleetError) as info:
            fleet.connect_all(step=lambda: world.advance(0.01))
        text = str(info.value)
        assert list(info.value.failures) == ["r2"]
        assert "r2 at sim://r2" in text and "robot id 2" in text and "7" in text
        assert "mitotiani flash" in text
        fleet.close()


def test_two_robots_on_one_port_are_refused_naming_both():
    desc = load_robot()
    with two_robots() as world:
        fleet = LinkManager([RobotEntry("r1", "sim://r1", 1, desc), RobotEntry("r2", "sim://r1", 2, desc)],
                            clock=world.now)
        with pytest.raises(FleetError) as info:
            fleet.connect_all(step=lambda: world.advance(0.01))
        text = str(info.value)
        assert "sim://r1" in text and "r1" in text and "r2" in text and "one port" in text
        assert "did not answer hello" not in text
        fleet.close()


def test_robots_without_an_id_in_the_config_are_not_checked():
    desc = load_robot()
    with two_robots() as world:
        fleet = LinkManager([RobotEntry("a", "sim://r2", None, desc)], clock=world.now)
        fleet.connect_all(step=lambda: world.advance(0.01))
        assert fleet["a"].identity.robot_id == 2
        fleet.close()
