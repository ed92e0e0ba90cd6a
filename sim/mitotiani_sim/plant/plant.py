"""The plant of n robots: two gearmotors each, their encoders and the body kinematics,
stepped a period at a time by the compiled loops of kernel.py.

Wheel w of the flat wheel arrays is robot w // 2, side w % 2 (0 = left, 1 = right)."""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING
from collections.abc import Sequence

import numpy as np

from mitotiani.robot import RobotDescription
from mitotiani.vision.track import wrap   # noqa: F401  (the package's angle wrap)

from . import kernel, traction
from .encoder import EDGE_DTYPE, counts
from .motor import MotorModel, zoh_step

if TYPE_CHECKING:
    from ..fleet import RobotBuild

_DUTY_TYPES = (np.float32, np.float64)


@dataclass(frozen=True)
class Slip:
    """Ground travel = scale * wheel_radius * wheel angle * (1 + noise * N(0, 1)), the noise
    drawn per wheel per sub-step. scale < 1 models a wheel that slips on the floor."""

    scale: float = 1.0
    noise: float = 0.0

    def __post_init__(self):
        if not (0.0 < self.scale <= 1.5 and math.isfinite(self.scale)):
            raise ValueError(f"slip scale must be in (0, 1.5], got {self.scale!r}")
        if not (0.0 <= self.noise < 1.0):
            raise ValueError(f"slip noise must be in [0, 1), got {self.noise!r}")


class Plant:
    def __init__(self, robot: RobotDescription, initial_poses: np.ndarray,
                 slip: Slip = Slip(), substep_s: float = 1e-3,
                 rng: np.random.Generator | None = None,
                 builds: Sequence[RobotBuild] | None = None):
        """robot: the description (gear ratio, encoder, tyre). builds: each robot as built
        (its wheels, motors, tyres, wheel base, pack; mitotiani_sim.fleet); None: all built
        as described, from ideal packs on an ideal floor (no sag, no rolling resistance:
        the plant before those were modelled)."""
        poses = np.array(initial_poses, dtype=float)
        if poses.ndim != 2 or poses.shape[1] != 3 or not np.isfinite(poses).all():
            raise ValueError(f"initial poses must be a finite (n, 3) array of x, y, theta; got shape {poses.shape}")
        if not 1e-5 <= substep_s <= 0.01:
            raise ValueError(f"plant sub-step must be within 10 µs .. 10 ms, got {substep_s} s")
        self.robot = robot
        self.model = MotorModel.from_robot(robot)
        needed, grip = traction.start_traction(robot)
        if needed > grip:       # the plant would roll a wheel that spins in a lab
            warnings.warn(f"robot {robot.name}: a full-duty start asks {needed:.2f} N of a tyre "
                          f"that grips {grip:.2f} N (tyre.floor_friction); the simulator does "
                          f"not model wheel spin in free driving (docs/simulator.md, Tyres)",
                          stacklevel=2)
        self.n = len(poses)
        if builds is not None and len(builds) != self.n:
            raise ValueError(f"need one robot build per robot ({self.n}), got {len(builds)}")
        self.builds = None if builds is None else tuple(builds)
        for i, b in enumerate(self.builds or ()):
            if b.left.motor.battery_v != b.right.motor.battery_v:
                raise ValueError(f"robot build {i}: one pack drives both motors, got battery_v "
                                 f"{b.left.motor.battery_v} and {b.right.motor.battery_v}")
        self.internal_ohm = np.array([b.battery_internal_ohm for b in self.builds]) \
            if self.builds is not None else np.zeros(self.n)
        self.load = np.zeros(2 * self.n)      # external torque on each motor shaft [N m]
        self._tyres = None                    # (capacity, slip gain) per wheel, once needed
        self.pose = poses
        self.x = np.zeros((2 * self.n, 3))    # per wheel: current, shaft speed, shaft angle
        self.slip = slip
        self.substep_us = substep_s * 1e6
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._last = None                     # (t0_us, t1_us, sub-steps) of the last step
        self._path = None                     # its (poses (K+1, n, 3), wheel states (K+1, 2n, 3))
        self._constants: dict[int, tuple] = {}     # per period length
        self._phase = np.zeros(2 * self.n, dtype=np.int64)
        self._duty_in = self._duty_flat = None    # the last duty array and its flat view
        self._m = 0                           # edges of the last step, in the buffers:
        self._edge_buffers(64 * self.n)       # grown when a period has more
        self.edge_starts = np.zeros(self.n + 1, dtype=np.intp)   # robot i's: [i] .. [i + 1], in place

    def wheel_speeds(self) -> np.ndarray:
        """True wheel speeds [rad/s] at the wheel (after the gearbox), shape (n, 2)."""
        return (self.x[:, 1] / self.model.gear_ratio).reshape(self.n, 2)

    def wheel_angles(self) -> np.ndarray:
        return (self.x[:, 2] / self.model.gear_ratio).reshape(self.n, 2)

    def currents(self) -> np.ndarray:
        return self.x[:, 0].reshape(self.n, 2)

    def state_at(self, t_us: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(poses (n, 3), wheel speeds (n, 2), wheel angles (n, 2)) at a time inside the last
        step, linearly interpolated between its sub-steps (<= 1 ms apart by default)."""
        if self._last is None or t_us >= self._last[1]:
            return self.pose.copy(), self.wheel_speeds(), self.wheel_angles()
        j, f = self._substep_at(t_us)
        states = self._path[1]
        s = (states[j] + f * (states[j + 1] - states[j])) * (1.0 / self.model.gear_ratio)
        return self._pose_between(j, f), s[:, 1].reshape(self.n, 2), s[:, 2].reshape(self.n, 2)

    def pose_at(self, t_us: float) -> np.ndarray:
        """Poses (n, 3) as state_at gives them, without the wheels (the camera's question)."""
        if self._last is None or t_us >= self._last[1]:
            return self.pose.copy()
        return self._pose_between(*self._substep_at(t_us))

    def substep_at(self, t_us: float) -> tuple[int, float] | None:
        """Where pose_at looks: (sub-step j of path, fraction f in it), or None when it
        gives the pose at the end of the last step."""
        return None if self._last is None or t_us >= self._last[1] else self._substep_at(t_us)

    def _substep_at(self, t_us: float) -> tuple[int, float]:
        """(sub-step j, fraction f in it) of a time inside the last step."""
        t0, t1, k = self._last
        h = (t1 - t0) / k
        j = min(max(int((t_us - t0) // h), 0), k - 1)
        return j, (t_us - t0 - j * h) / h

    def _pose_between(self, j: int, f: float) -> np.ndarray:
        pose = np.empty((self.n, 3))
        kernel.pose_between(self._path[0], j, f, pose)
        return pose

    @property
    def path(self) -> np.ndarray | None:
        """The last step's sub-step poses (K+1, n, 3), for a contact model to correct."""
        return None if self._path is None else self._path[0]

    def rezero_encoders(self, robot: int) -> None:
        """Make robot's encoders read A = B = 0 at their present angle, as the SIL firmware
        assumes after a reset (mitotiani_sil.h); their edges stay where they are."""
        w = slice(2 * robot, 2 * robot + 2)
        self._phase[w] = counts(self.x[w, 2], self.robot.encoder.counts_per_motor_rev)

    def step(self, duty: np.ndarray, t0_us: int, dt_us: int) -> tuple[np.ndarray, np.ndarray]:
        """Advance dt_us microseconds from t0_us (µs on the firmware clocks) with signed
        duties (n, 2) held constant. Returns (edges, robot_of_each_edge), see encoder."""
        m = self.period(duty, t0_us, dt_us)
        return self._rows[:m].copy().view(EDGE_DTYPE).reshape(-1), self._robot_of[:m].copy()

    def period(self, duty: np.ndarray, t0_us: int, dt_us: int) -> int:
        """step() for the world's period loop: the edges stay in the plant's buffers until
        the next period (edge_rows, edge_robots, edge_starts; edges_address for C callers).
        Returns how many there are."""
        # Everything but the duties and the noise is fixed for a period length: built once,
        # so that a period costs the compiled loop plus a handful of Python operations.
        c = self._constants.get(dt_us)
        if c is None:
            if dt_us <= 0:
                raise ValueError(f"plant step must be > 0 µs, got {dt_us}")
            k = max(1, math.ceil(dt_us / self.substep_us))
            c = self._constants[dt_us] = (k, *self._period_constants(dt_us, k))
        k, phi, gam, wheel_c, robot_c, scale, h_us, ones, path, states = c
        # The world's float32 duties go in as they are (widening them is exact, in the loop);
        # the world hands the same array every period: its flat view is kept.
        if duty is self._duty_in:
            duty = self._duty_flat
        elif type(duty) is np.ndarray and duty.dtype in _DUTY_TYPES and duty.flags.c_contiguous:
            self._duty_in, duty = duty, duty.reshape(-1)      # a view: it sees every change
            self._duty_flat = duty
        else:
            duty = np.asarray(duty, dtype=float).ravel()
        noise = ones
        if self.slip.noise:
            noise = 1.0 + self.slip.noise * self.rng.standard_normal((k, 2 * self.n))
        self._last = (t0_us, t0_us + dt_us, k)
        t0 = int(t0_us)
        m = kernel.period(self.x, duty, phi, gam, wheel_c, robot_c, self.load, self.pose, noise,
                          scale, t0, h_us, self._phase, path, states, self.edge_starts,
                          self._rows, self._robot_of)
        if m > len(self._rows):       # more edges than ever: room for them, then write them
            self._edge_buffers(max(m, 2 * len(self._rows)))
            kernel.edges(states[:, :, 2], scale, t0, h_us, self._phase, 2, self.edge_starts,
                         self._rows, self._robot_of)
        self._m = m
        self._path = (path, states)    # overwritten by the next step of this length: only
        return m                       # the last step is looked inside

    def _edge_buffers(self, rows: int) -> None:
        self._rows = np.empty((rows, 2), np.uint32)
        self._robot_of = np.empty(rows, np.intp)
        self.edges_address = self._rows.ctypes.data

    @property
    def edge_rows(self) -> np.ndarray:
        """The last period's edges as uint32 rows [t_us, wheel | ab << 8] (a view)."""
        return self._rows[:self._m]

    @property
    def edge_robots(self) -> np.ndarray:
        """The robot of each of the last period's edges (a view)."""
        return self._robot_of[:self._m]

    @property
    def traction_limit(self) -> np.ndarray:
        """Per wheel (2n,) the most torque [N m] at its motor shaft that its tyre's
        sliding friction can put on it: mu N R through the gearbox."""
        if self._tyres is None:
            self._tyres = self._tyre_constants()
        return self._tyres[0]

    def hold(self, robots: np.ndarray, shift: np.ndarray, period_s: float) -> None:
        """The contacts moved these robots (k,) by shift (k, 2) [m] from where their wheels
        took them over the last period: the floor's friction on their sliding tyres loads
        their motors over the next one (traction.slip_loads); every other wheel is free."""
        capacity, gain = self.traction_limit, self._tyres[1]
        self.load[:] = 0.0
        if len(robots):
            th = self.pose[robots, 2]
            along = shift[:, 0] * np.cos(th) + shift[:, 1] * np.sin(th)
            w = np.stack([2 * robots, 2 * robots + 1], axis=1)
            self.load[w] = traction.slip_loads(along, period_s, capacity[w], gain[w])

    def _wheels(self) -> tuple[list[MotorModel], list[float], list[float], list[float], list[float]]:
        """Per wheel its motor model, radius, gearbox efficiency and tyre's rolling
        resistance, per robot its wheel base: as built, or (no builds) self.model and the
        description's geometry for all, rolling freely."""
        m = self.robot.motor
        if self.builds is None:
            g, nw = self.robot.geometry, 2 * self.n
            return ([self.model] * nw, [g.wheel_radius_m] * nw, [m.gear_efficiency] * nw,
                    [0.0] * nw, [g.wheel_base_m] * self.n)
        gear = self.model.gear_ratio
        wheels = [w for b in self.builds for w in b.wheels]
        return ([MotorModel.from_motor(w.motor, gear) for w in wheels], [w.radius_m for w in wheels],
                [w.motor.gear_efficiency for w in wheels], [w.rolling_resistance for w in wheels],
                [b.wheel_base_m for b in self.builds])

    def _tyre_constants(self) -> tuple[np.ndarray, np.ndarray]:
        """Per wheel the most torque its tyre's sliding friction puts on the motor shaft,
        mu N R through the gearbox, and its slip gain J / (mu N R^2) (traction.slip_loads)."""
        models, radii, effs, _, _ = self._wheels()
        n_load = traction.wheel_load_n(self.robot)
        grip = self.robot.tyre.floor_friction * n_load
        radii, effs = np.array(radii), np.array(effs)
        gear = self.model.gear_ratio
        wheel_inertia = np.array([mm.inertia for mm in models]) * gear * gear
        return traction.at_shaft(grip * radii, gear, effs), wheel_inertia / (grip * radii ** 2)

    def _period_constants(self, dt_us: int, k: int) -> tuple:
        models, radii, effs, c_rr, bases = self._wheels()
        steps = [zoh_step(m, int(dt_us), int(k)) for m in models]
        phi, gam = np.stack([s[0] for s in steps]), np.stack([s[1] for s in steps])
        per_wheel = lambda f: np.array([f(m) for m in models])  # noqa: E731
        coulomb = per_wheel(lambda m: m.coulomb)
        if any(c_rr):      # the tyre's rolling resistance: one more friction torque of the wheel
            n_load = traction.wheel_load_n(self.robot)
            coulomb = coulomb + traction.at_shaft(np.array(c_rr) * n_load * np.array(radii),
                                                  self.model.gear_ratio, np.array(effs))
        wheel_c = np.stack([np.array([s[2] for s in steps]), per_wheel(lambda m: m.resistance_ohm),
                            coulomb, per_wheel(lambda m: m.k / m.resistance_ohm),
                            np.array([r / self.robot.encoder.gear_ratio * self.slip.scale for r in radii])])
        robot_c = np.stack([per_wheel(lambda m: m.battery_v)[0::2],      # one pack per robot
                            self.internal_ohm, np.array([0.5 / b for b in bases])])
        return (phi, gam, wheel_c, robot_c, self.robot.encoder.counts_per_motor_rev / (2 * np.pi),
                dt_us / k, np.ones((k, 2 * self.n)), np.empty((k + 1, self.n, 3)),
                np.empty((k + 1, 2 * self.n, 3)))
