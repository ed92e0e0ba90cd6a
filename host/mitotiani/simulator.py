"""The host's one seam to a simulator: what it asks of one, and how it finds it.

The host never imports a simulator. An installed simulator declares an entry point in the
group `mitotiani.simulators` (its package metadata, e.g. pyproject.toml's
`[project.entry-points."mitotiani.simulators"]`) naming an object, usually a module, that
provides what `Simulator` lists. Commands that need one call `load_simulator()` when they
run, so importing the host or building its command line loads no simulator. Loading it
also lets the simulator register its `sim://` URL handler with pyserial.
"""
from __future__ import annotations

from collections.abc import Sequence
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    import numpy as np

    from mitotiani.robot import RobotDescription
    from mitotiani.runner.config import ExperimentConfig
    from mitotiani.runner.suite import Session

ENTRY_POINT_GROUP = "mitotiani.simulators"


class SimulatedPorts(Protocol):
    """A simulated world whose robots answer on `sim://<name>` ports in this process. It
    runs in lockstep: its clock moves only when advanced."""

    def now(self) -> float: ...

    def advance(self, dt: float) -> None: ...

    def close(self) -> None: ...


class Simulator(Protocol):
    def open_session(self, run: ExperimentConfig, starts: np.ndarray) -> Session:
        """The simulated world of a run (a `runner.suite.SessionFactory`), connected and
        ready, in lockstep."""
        ...

    def serve_ports(self, *, robot: RobotDescription, names: Sequence[str],
                    robot_ids: Sequence[int], poses: Sequence[Sequence[float]],
                    robot_keys: Sequence[bytes | None] | None = None) -> SimulatedPorts:
        """Robots of one description at `poses`, running the firmware, on `sim://<name>`,
        each flashed with its key of `robot_keys` (None: the test key). Raises ValueError
        (or a firmware build error) when they cannot be started."""
        ...


class SimulatorUnavailable(RuntimeError):
    """No simulator can be loaded; the message says what to install."""


def load_simulator() -> Simulator:
    """The installed simulator. Raises SimulatorUnavailable when there is none, several, or
    its entry point does not load (metadata left from an older install)."""
    found = sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: ep.name)
    if not found:
        raise SimulatorUnavailable(
            "this command needs the simulator, which is not installed (no "
            f"'{ENTRY_POINT_GROUP}' entry point): install the project with its sim/ package "
            "(bash scripts/setup.sh, or pip install -e .)")
    if len(found) > 1:
        raise SimulatorUnavailable(
            f"several simulators are installed ({', '.join(ep.name for ep in found)}); "
            "uninstall all but one")
    try:
        return found[0].load()
    except ImportError as exc:
        raise SimulatorUnavailable(
            f"the simulator's entry point {found[0].value!r} does not load ({exc}): "
            "reinstall the project (bash scripts/setup.sh, or pip install -e .)") from exc
