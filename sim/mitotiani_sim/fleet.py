"""A fleet of robots as built: each simulated robot's true wheels, motors, wheel base,
battery pack and marker placement, drawn from its description's manufacturing tolerances.

Home-made robots of one design differ (docs/robot.md gives each tolerance and its source);
the host and the firmware know only the description, as in a lab. Only the simulator's
plant and camera see a `RobotBuild`. Robot i draws from its own generator, seeded by (run
seed, FLEET_STREAM, i), so adding a robot leaves the others as they were.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from collections.abc import Sequence

import numpy as np

from mitotiani.robot import Motor, RobotDescription
from mitotiani.vision.marker_placement import marker_poses_from_axles

# Tags the fleet's random stream apart from the world's and the camera's.
FLEET_STREAM = 11
# Tags the fast pose mode's detection noise (one stream per marker, RobotStreams).
POSE_NOISE_STREAM = 7


@dataclass(frozen=True)
class WheelBuild:
    """One wheel and its gearmotor as built."""

    radius_m: float
    motor: Motor
    rolling_resistance: float = 0.0     # C_rr of its tyre on the floor


@dataclass(frozen=True)
class MarkerPlacement:
    """Where the marker plate really sits: its centre dx (forward), dy (left) from the axle
    centre in the body frame, its heading from the body's, its height from the nominal."""

    dx_m: float = 0.0
    dy_m: float = 0.0
    rotation_rad: float = 0.0
    dz_m: float = 0.0


@dataclass(frozen=True)
class RobotBuild:
    left: WheelBuild
    right: WheelBuild
    wheel_base_m: float
    marker: MarkerPlacement
    battery_internal_ohm: float = 0.0   # its pack's: the terminal voltage sags by I x this

    @classmethod
    def nominal(cls, robot: RobotDescription) -> RobotBuild:
        """A robot built exactly as described."""
        wheel = WheelBuild(robot.geometry.wheel_radius_m, robot.motor, robot.tyre.rolling_resistance)
        return cls(wheel, wheel, robot.geometry.wheel_base_m, MarkerPlacement(),
                   robot.motor.battery_internal_ohm)

    @property
    def wheels(self) -> tuple[WheelBuild, WheelBuild]:
        return self.left, self.right

    def to_dict(self) -> dict:
        """The build as JSON-able numbers, each wheel's value as [left, right] (run meta)."""
        per_wheel = {k: [getattr(w.motor, k) for w in self.wheels]
                     for k in ("back_emf_v_s_rad", "resistance_ohm", "coulomb_n_m",
                               "viscous_n_m_s_rad", "gear_efficiency")}
        m = self.marker
        return {"wheel_radius_m": [w.radius_m for w in self.wheels],
                "wheel_base_m": self.wheel_base_m, **per_wheel,
                "marker_offset_m": [m.dx_m, m.dy_m], "marker_rotation_rad": m.rotation_rad,
                "marker_height_offset_m": m.dz_m, "battery_v": self.left.motor.battery_v,
                "battery_internal_ohm": self.battery_internal_ohm,
                "rolling_resistance": [w.rolling_resistance for w in self.wheels]}


def _unit_draws(rng: np.random.Generator, distribution: str, size: int) -> np.ndarray:
    """size draws in [-1, 1], in tolerance units."""
    if distribution == "uniform":
        return rng.uniform(-1.0, 1.0, size)
    return np.clip(rng.standard_normal(size) / 3.0, -1.0, 1.0)   # sigma = tolerance / 3


def draw_build(robot: RobotDescription, seed: int, index: int) -> RobotBuild:
    """Robot `index` of a fleet of this description, as built, for the run `seed`."""
    tol = robot.tolerances
    rng = np.random.default_rng(np.random.SeedSequence([seed, FLEET_STREAM, index]))
    # A fixed order of draws: 5 per wheel (left, right), then the body's 5, then the
    # battery, its internal resistance, each tyre's rolling resistance (new draws go
    # last, so that older ones keep their values).
    u = iter(_unit_draws(rng, tol.distribution, 19).tolist())
    m = robot.motor

    def wheel() -> WheelBuild:
        radius = robot.geometry.wheel_radius_m + tol.wheel_radius_m * next(u)
        k = m.back_emf_v_s_rad * (1.0 + tol.back_emf_rel * next(u))
        r_ohm = m.resistance_ohm * (1.0 + tol.resistance_rel * next(u))
        friction = 1.0 + tol.friction_rel * next(u)
        eff = min(1.0, m.gear_efficiency * (1.0 + tol.gear_efficiency_rel * next(u)))
        return WheelBuild(radius, replace(m, back_emf_v_s_rad=k, resistance_ohm=r_ohm,
                                          coulomb_n_m=m.coulomb_n_m * friction,
                                          viscous_n_m_s_rad=m.viscous_n_m_s_rad * friction,
                                          gear_efficiency=eff))

    left, right = wheel(), wheel()
    base = robot.geometry.wheel_base_m + tol.wheel_base_m * next(u)
    marker = MarkerPlacement(dx_m=tol.marker_offset_m * next(u), dy_m=tol.marker_offset_m * next(u),
                             rotation_rad=tol.marker_rotation_rad * next(u),
                             dz_m=tol.marker_height_m * next(u))
    battery = m.battery_v + tol.battery_v * next(u)     # one pack drives both motors
    r_int = m.battery_internal_ohm * (1.0 + tol.battery_internal_rel * next(u))
    c_rr = robot.tyre.rolling_resistance
    left, right = (replace(w, motor=replace(w.motor, battery_v=battery),
                           rolling_resistance=c_rr * (1.0 + tol.rolling_resistance_rel * next(u)))
                   for w in (left, right))
    return RobotBuild(left, right, base, marker, r_int)


def draw_fleet(robot: RobotDescription, n: int, seed: int) -> list[RobotBuild]:
    """The n robots of a run, each drawn as built from the description's tolerances."""
    return [draw_build(robot, seed, i) for i in range(n)]


class RobotStreams:
    """Independent standard-normal streams, one per robot, robot i's seeded by (run seed,
    stream, i) as its build is: adding a robot leaves the others' draws as they were.
    normal() gives the next (n, width) draws; each generator is called once a block of
    `block` rows (the same values as row by row: numpy draws a block as the scalars in
    sequence), so a frame costs no call per robot."""

    def __init__(self, seed: int, stream: int, n: int, width: int, block: int = 256):
        self._gens = [np.random.default_rng(np.random.SeedSequence([seed, stream, i])) for i in range(n)]
        self._shape, self._block = (block, width), block
        self._rows = np.zeros((0, n, width))
        self._at = 0

    def normal(self) -> np.ndarray:
        if self._at == len(self._rows):
            self._rows = np.stack([g.standard_normal(self._shape) for g in self._gens], axis=1)
            self._at = 0
        self._at += 1
        return self._rows[self._at - 1]


def marker_offsets(builds: Sequence[RobotBuild]) -> np.ndarray | None:
    """(n, 3) body-frame dx, dy, dtheta of the markers, or None when every marker sits on
    its axle centre (the camera then sees the true poses unchanged)."""
    off = np.array([[b.marker.dx_m, b.marker.dy_m, b.marker.rotation_rad] for b in builds])
    return off if off.any() else None


def marker_heights(robot: RobotDescription, builds: Sequence[RobotBuild]) -> np.ndarray | None:
    """(n,) how high each robot's plate really sits, or None when every one sits at the
    description's height (what the host's localizer assumes)."""
    dz = np.array([b.marker.dz_m for b in builds])
    return robot.geometry.height_m + dz if dz.any() else None


def marker_poses(poses: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Where the camera sees each marker: the body poses (n, 3) moved by their offsets
    (the host's marker_placement holds the transform and its inverse together)."""
    return marker_poses_from_axles(poses, offsets)
