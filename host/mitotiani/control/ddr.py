"""From a control-point velocity u to the wheel speeds of a differential-drive robot, and
back (DESIGN eq. 10–12), vectorised over robots.

Point P lies ℓ ahead of the axle centre: P = (x + ℓ cos θ, y + ℓ sin θ) and
Ṗ = [[cos θ, −ℓ sin θ], [sin θ, ℓ cos θ]] [v, ω] (eq. 11), whose inverse is
[v, ω] = [[cos θ, sin θ], [−sin θ/ℓ, cos θ/ℓ]] u. Wheels (eq. 12):
ω_l = (2v − ωL)/(2R), ω_r = (2v + ωL)/(2R).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mitotiani.robot import RobotDescription, load_robot


@dataclass(frozen=True)
class DdrGeometry:
    """What the mapping needs from a robot description (SI units)."""

    wheel_radius_m: float
    wheel_base_m: float
    control_point_m: float
    max_wheel_speed_rad_s: float

    def __post_init__(self):
        for name in ("wheel_radius_m", "wheel_base_m", "max_wheel_speed_rad_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if self.control_point_m == 0 or not np.isfinite(self.control_point_m):
            raise ValueError("control_point_m (ℓ) must be finite and ≠ 0: with ℓ = 0 the "
                             "robot cannot move sideways and eq. 11 has no inverse")

    @classmethod
    def from_robot(cls, robot: RobotDescription | str | None = None) -> DdrGeometry:
        """From a robot description (default: the bundled reference robot)."""
        if not isinstance(robot, RobotDescription):
            robot = load_robot() if robot is None else load_robot(robot)
        g, lim = robot.geometry, robot.limits
        return cls(g.wheel_radius_m, g.wheel_base_m, g.control_point_m,
                   lim.max_wheel_speed_rad_s)


# A handful of robots pays numpy's per-call overhead (~0.5 µs), not its arithmetic, so
# fewer calls is what makes the small-fleet step fast: turning u into the body frame is one
# complex multiplication by e^{−iθ} instead of six real operations.


def _as_complex(xy: np.ndarray) -> np.ndarray:
    """(n, 2) floats -> (n,) complex x + iy (a view when already contiguous)."""
    return np.ascontiguousarray(xy, dtype=np.float64).view(np.complex128).reshape(-1)


def control_point(pose: np.ndarray, ell: float) -> np.ndarray:
    """P (n, 2) from poses (n, 3) = (x, y, θ)."""
    theta = pose[:, 2]
    # cos and sin straight into the columns (complex exp is slower for many robots)
    p = np.empty((len(theta), 2))
    np.cos(theta, out=p[:, 0])
    np.sin(theta, out=p[:, 1])
    p *= ell
    p += pose[:, :2]
    return p


def unicycle_from_point_velocity(u: np.ndarray, theta: np.ndarray,
                                 ell: float) -> tuple[np.ndarray, np.ndarray]:
    """(v, ω), each (n,), that move P with velocity u (n, 2): eq. 11 inverted, i.e. u
    turned by −θ into the body frame is (v, ℓω)."""
    body = _as_complex(u) * np.exp(-1j * np.asarray(theta, dtype=np.float64))
    return body.real, body.imag / ell


def point_velocity_from_unicycle(v: np.ndarray, omega: np.ndarray, theta: np.ndarray,
                                 ell: float) -> np.ndarray:
    """Ṗ (n, 2) for body speeds (v, ω): eq. 11."""
    c, s = np.cos(theta), np.sin(theta)
    return np.column_stack([c * v - ell * s * omega, s * v + ell * c * omega])


def wheels_from_unicycle(v: np.ndarray, omega: np.ndarray, wheel_radius: float,
                         wheel_base: float) -> tuple[np.ndarray, np.ndarray]:
    """(ω_l, ω_r) in rad/s: eq. 12."""
    half = 0.5 * omega * wheel_base
    return (v - half) / wheel_radius, (v + half) / wheel_radius


def unicycle_from_wheels(w_left: np.ndarray, w_right: np.ndarray, wheel_radius: float,
                         wheel_base: float) -> tuple[np.ndarray, np.ndarray]:
    """(v, ω) from wheel speeds: eq. 12 inverted (odometry)."""
    return (0.5 * wheel_radius * (w_left + w_right),
            wheel_radius * (w_right - w_left) / wheel_base)


def unicycle_from_wheel_rows(rows: list, radius: list, base: list) -> tuple[list, list]:
    """unicycle_from_wheels as Python floats, the same operations in the same order (so bit
    for bit): (left, right) rows and per-robot radius and base; for the few robots of a
    run loop, where numpy's per-call cost is most of the work."""
    v = [0.5 * r * (left + right) for (left, right), r in zip(rows, radius)]
    omega = [r * (right - left) / b for (left, right), r, b in zip(rows, radius, base)]
    return v, omega


def saturate_wheels(w_left: np.ndarray, w_right: np.ndarray,
                    limit: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scale both wheels of each robot by the same factor k ≤ 1 so that neither exceeds
    ``limit``: v and ω scale together, so the curvature ω/v and the direction of P's
    velocity are kept and only the speed drops. Returns (ω_l, ω_r, k)."""
    peak = np.maximum(np.abs(w_left), np.abs(w_right))
    k = limit / np.maximum(peak, limit)     # 1 when within the limit
    return w_left * k, w_right * k, k


class WheelCommand(NamedTuple):
    """Per-robot wheel speeds after saturation, and the factor k applied (1 = unsaturated).
    Immutable, and a tuple: made in a third of a frozen dataclass's time, every step."""

    left: np.ndarray
    right: np.ndarray
    scale: np.ndarray

    @property
    def saturated(self) -> np.ndarray:
        return self.scale < 1.0


class DdrMapper:
    """Control-point velocities → saturated wheel speeds for robots sharing one geometry."""

    def __init__(self, geometry: DdrGeometry | None = None):
        self.geometry = geometry or DdrGeometry.from_robot()

    def control_point(self, pose: np.ndarray) -> np.ndarray:
        return control_point(pose, self.geometry.control_point_m)

    def wheels(self, pose: np.ndarray, u: np.ndarray) -> WheelCommand:
        """Wheel speeds (rad/s) for robots at ``pose`` (n, 3) to move P with u (n, 2)."""
        g = self.geometry
        v, omega = unicycle_from_point_velocity(u, pose[:, 2], g.control_point_m)
        w_l, w_r = wheels_from_unicycle(v, omega, g.wheel_radius_m, g.wheel_base_m)
        return WheelCommand(*saturate_wheels(w_l, w_r, g.max_wheel_speed_rad_s))

    def point_velocity(self, pose: np.ndarray, w_left: np.ndarray,
                       w_right: np.ndarray) -> np.ndarray:
        """Ṗ (n, 2) that wheel speeds produce: the inverse, for odometry checks."""
        g = self.geometry
        v, omega = unicycle_from_wheels(w_left, w_right, g.wheel_radius_m, g.wheel_base_m)
        return point_velocity_from_unicycle(v, omega, pose[:, 2], g.control_point_m)
