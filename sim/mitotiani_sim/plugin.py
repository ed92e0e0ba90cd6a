"""The simulator as the host sees it: the object of this project's entry point in the
group `mitotiani.simulators` (pyproject.toml). It provides what the host's
`mitotiani.simulator.Simulator` protocol asks for; loading it imports `mitotiani_sim`,
which registers the `sim://` URL handler with pyserial."""
from __future__ import annotations

from collections.abc import Sequence

from mitotiani.robot import RobotDescription
from mitotiani_sim.session import open_sim_session as open_session
from mitotiani_sim.world import World

__all__ = ["open_session", "serve_ports"]


def serve_ports(*, robot: RobotDescription, names: Sequence[str], robot_ids: Sequence[int],
                poses: Sequence[Sequence[float]],
                robot_keys: Sequence[bytes | None] | None = None) -> World:
    """A lockstep world running the SIL firmware whose robots answer on sim://<name>,
    each with its key (None: the test key), as a robot flashed with `mitotiani flash --key`."""
    return World(poses, robot=robot, names=list(names), robot_ids=list(robot_ids),
                 robot_keys=robot_keys)
