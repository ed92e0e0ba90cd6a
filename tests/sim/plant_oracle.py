"""The plant in vectorised numpy: an independent implementation of the model that
mitotiani_sim.plant's compiled loops (kernel.py) run, kept as their test oracle
(test_plant_oracle.py holds the two to agreement). Not used by the simulator.

Motors: all sub-step states of all wheels from one matmul with the stacked zero-order-hold
matrices, sequential sub-steps only for wheels that meet zero speed (stick-slip). Bodies:
exact arcs as complex chords, summed. Encoders: edges of every sample interval at once."""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.linalg import expm

from mitotiani_sim.plant import EDGE_DTYPE, GRAY, MotorModel, Slip, counts


def wrap(angle: np.ndarray) -> np.ndarray:
    """Wrap to (-pi, pi]: pi - mod(pi - angle, 2 pi), whose -pi (a rounding) is pi."""
    out = np.pi - np.mod(np.pi - angle, 2 * np.pi)
    return np.where(out <= -np.pi, np.pi, out)


@lru_cache(maxsize=64)
def zoh_matrices(model: MotorModel, dt_us: int, k_steps: int) -> tuple[np.ndarray, ...]:
    """[Phi^j; sum_{i<j} Phi^i Gamma] transposed for j = 1..k_steps (shape (K, 5, 3)), the
    one-step matrices and the locked-rotor current decay, for dt_us split into k_steps."""
    a, b = model.continuous()
    h = dt_us * 1e-6 / k_steps
    aug = np.zeros((5, 5))
    aug[:3, :3], aug[:3, 3:] = a * h, b * h
    e = expm(aug)
    phi, gam = e[:3, :3], e[:3, 3:]
    phis, gams = np.empty((k_steps, 3, 3)), np.empty((k_steps, 3, 2))
    p, g = np.eye(3), np.zeros((3, 2))
    for j in range(k_steps):
        g = phi @ g + gam
        p = phi @ p
        phis[j], gams[j] = p, g
    # Electrical-only decay for a wheel held by static friction (w = 0, q fixed).
    decay = np.exp(-model.resistance_ohm / model.inductance_h * h * np.arange(1, k_steps + 1))
    # Row-vector form: [x, u] @ stack[j] = state after j + 1 sub-steps.
    stack = np.ascontiguousarray(np.concatenate([phis.transpose(0, 2, 1), gams.transpose(0, 2, 1)], axis=1))
    return stack, phi.T.copy(), gam.T.copy(), decay


class DriveTrain:
    """All wheels of all robots: state arrays of shape (n_wheels,)."""

    def __init__(self, model: MotorModel, n_wheels: int):
        self.model = model
        self.x = np.zeros((n_wheels, 3))      # columns: current, shaft speed, shaft angle
        self._z = np.zeros((n_wheels, 5))

    @property
    def current(self) -> np.ndarray:
        return self.x[:, 0]

    @property
    def shaft_speed(self) -> np.ndarray:
        return self.x[:, 1]

    @property
    def shaft_angle(self) -> np.ndarray:
        return self.x[:, 2]

    def step(self, duty: np.ndarray, dt_us: int, k_steps: int, load: np.ndarray | None = None,
             internal_ohm: np.ndarray | None = None) -> np.ndarray:
        """Advance by dt_us with duties held constant, in k_steps equal sub-steps; load:
        external shaft torque per wheel; internal_ohm: each robot's pack resistance (its
        two wheels are neighbours), whose sag makes the voltage change every sub-step.

        Returns the states at the end of every sub-step, shape (k_steps, n_wheels, 3);
        the state is left at the last one."""
        m = self.model
        load = np.zeros(len(self.x)) if load is None else load
        stack, phi1, gam1, decay = zoh_matrices(m, int(dt_us), int(k_steps))
        clipped = np.clip(duty, -1.0, 1.0)
        if internal_ohm is not None and np.any(internal_ohm):
            xs = _stick_slip(m, self.x, _sagging(m, clipped, np.repeat(internal_ohm, 2)),
                             load, phi1, gam1, decay[0], k_steps)
            self.x = xs[-1].copy()
            return xs
        # z = [i, w, q, V, tf] per wheel, so that one matmul gives every sub-step state.
        z = self._z
        z[:, :3] = self.x
        volts = z[:, 3]
        np.multiply(clipped, m.battery_v, out=volts)
        direction = _friction_direction(m, z[:, 1], volts, load)
        np.multiply(direction, -m.coulomb, out=z[:, 4])
        z[:, 4] += load
        xs = z @ stack                                             # (K, n, 3)
        if not direction.all():
            held = direction == 0
            x0 = z[held]
            i_ss = x0[:, 3] / m.resistance_ohm
            xs[:, held, 0] = i_ss + (x0[:, 0] - i_ss) * decay[:, None]
            xs[:, held, 1] = 0.0
            xs[:, held, 2] = x0[:, 2]
        # A moving wheel whose speed changes sign has met zero speed: redo it sub-step by sub-step.
        signed = xs[:, :, 1] * direction
        if signed.min() < 0:
            crossed = (signed < 0).any(axis=0)
            const = volts[crossed].copy()
            xs[:, crossed] = _stick_slip(m, z[crossed, :3], lambda x: const, load[crossed],
                                         phi1, gam1, decay[0], k_steps)
        self.x = xs[-1].copy()
        return xs


def _friction_direction(m: MotorModel, speed: np.ndarray, volts: np.ndarray, load: np.ndarray) -> np.ndarray:
    """Coulomb friction opposes the motion; at rest it opposes the (quasi-static) stall
    torque plus the load if they beat static friction, else the wheel stays (0)."""
    drive = volts * (m.k / m.resistance_ohm) + load
    breakaway = np.where(np.abs(drive) > m.coulomb, np.sign(drive), 0.0)
    return np.where(speed == 0, breakaway, np.sign(speed))


def _sagging(m: MotorModel, duty: np.ndarray, r_int: np.ndarray):
    """Each wheel's terminal voltage for the wheels' states, its robot's pack sagging:
    V = E - R_int (d_l i_l + d_r i_r), i = (d V - k w) / R, solved for V."""
    def volts(x: np.ndarray) -> np.ndarray:
        back = (r_int * duty * (m.k / m.resistance_ohm) * x[:, 1]).reshape(-1, 2).sum(axis=1)
        gain = (r_int * duty * duty / m.resistance_ohm).reshape(-1, 2).sum(axis=1)
        return duty * np.repeat((m.battery_v + back) / (1.0 + gain), 2)
    return volts


def _stick_slip(m: MotorModel, x: np.ndarray, volts_of, load: np.ndarray,
                phi_t: np.ndarray, gam_t: np.ndarray, decay1: float, k_steps: int) -> np.ndarray:
    """Sequential sub-steps (for the few wheels that reach zero speed in this step, or all
    when the voltage moves): each sub-step at volts_of(state), a wheel stops at a zero
    crossing, stays stuck while the drive torque is below Coulomb friction, and breaks away
    (either way) when it is above."""
    out = np.empty((k_steps,) + x.shape)
    x = x.copy()
    for j in range(k_steps):
        volts = volts_of(x)
        direction = _friction_direction(m, x[:, 1], volts, load)
        held = direction == 0
        u = np.stack([volts, -m.coulomb * direction + load], axis=1)
        nxt = x @ phi_t + u @ gam_t
        i_ss = volts / m.resistance_ohm
        nxt[held, 0] = i_ss[held] + (x[held, 0] - i_ss[held]) * decay1
        nxt[held, 1:] = x[held, 1:]
        stop = ~held & (nxt[:, 1] * direction < 0)
        nxt[stop, 1] = 0.0
        x = nxt
        out[j] = x
    return out

def arc_steps(pose: np.ndarray, d_left: np.ndarray, d_right: np.ndarray,
              wheel_base: float) -> tuple[np.ndarray, np.ndarray]:
    """Per sub-step displacement and heading for ground travel d_left, d_right [m] per wheel
    per sub-step, shape (K, n), from pose (n, 3). Returns (chords as complex x + iy, shape
    (K, n); unwrapped heading after each sub-step, shape (K, n))."""
    ds = 0.5 * (d_left + d_right)                       # arc length
    dth = (d_right - d_left) * (1.0 / wheel_base)       # heading change
    heading = np.cumsum(dth, axis=0)
    heading += pose[:, 2]
    half = 0.5 * dth
    half = np.where(half == 0.0, 1e-20, half)           # sin(x)/x at 0 is 1 (as np.sinc does)
    chord = ds * np.sin(half) / half
    return chord * np.exp(1j * (heading - half)), heading


def path_from_steps(pose: np.ndarray, steps: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Poses after each sub-step, shape (K, n, 3), heading wrapped to (-pi, pi]."""
    xy = np.cumsum(steps, axis=0)
    path = np.empty(steps.shape + (3,))
    path[..., 0] = pose[:, 0] + xy.real
    path[..., 1] = pose[:, 1] + xy.imag
    path[..., 2] = wrap(heading)
    return path


def integrate_arcs(pose: np.ndarray, d_left: np.ndarray, d_right: np.ndarray,
                   wheel_base: float) -> np.ndarray:
    """Poses after each of K sub-steps with ground travel d_left, d_right [m] per wheel per
    sub-step, shape (K, n). pose: (n, 3) [x, y, theta]. Returns the path, shape (K, n, 3)
    (heading wrapped to (-pi, pi]); the last row is the final pose."""
    return path_from_steps(pose, *arc_steps(pose, d_left, d_right, wheel_base))


def final_pose(pose: np.ndarray, steps: np.ndarray, heading: np.ndarray) -> np.ndarray:
    xy = steps.sum(axis=0)
    out = np.empty_like(pose)
    out[:, 0] = pose[:, 0] + xy.real
    out[:, 1] = pose[:, 1] + xy.imag
    out[:, 2] = wrap(heading[-1])
    return out


def arc_pose(pose: np.ndarray, v, w, t: float) -> np.ndarray:
    """Closed-form pose after moving with constant v, w for t seconds (reference solution):
    v/w (sin(th + w t) - sin th) written as v t sinc(w t / 2) cos(th + w t / 2), stable at w = 0."""
    x, y, th = pose[..., 0], pose[..., 1], pose[..., 2]
    chord = v * t * np.sinc(w * t / (2 * np.pi))
    mid = th + 0.5 * w * t
    return np.stack([x + chord * np.cos(mid), y + chord * np.sin(mid), wrap(th + w * t)], axis=-1)


def numpy_edges(angles: np.ndarray, t0_us: int, h_us: float, counts_per_rev: int,
                wheels_per_robot: int = 2, phase: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Edge events from shaft angles sampled every h_us microseconds.

    angles: (K+1, n_wheels) shaft angles at t0_us + j*h_us (row 0 = start of the step).
    Wheel w belongs to robot w // wheels_per_robot and is wheel w % wheels_per_robot there.
    phase (n_wheels,) counts: the A/B levels are those of count - phase (a firmware reset
    starts its decoder at 00, see Plant.rezero_encoders).
    Returns (edges, robot_index): edges sorted by robot then time, each edge's time
    interpolated linearly within its sample interval; robot_index per edge."""
    scale = counts_per_rev / (2 * np.pi)
    nw = angles.shape[1]
    c = np.floor(angles * scale)                                 # counts (exact in float64)
    delta = c[1:] - c[:-1]                                       # (K, n_wheels)
    nz = np.flatnonzero(delta)                                   # sample intervals with edges
    if nz.size == 0:
        return np.zeros(0, dtype=EDGE_DTYPE), np.zeros(0, dtype=np.intp)
    d = delta.ravel()[nz]
    n_per = np.abs(d).astype(np.intp)
    total = int(n_per.sum())
    j, wheel = np.divmod(nz, nw)
    q0 = angles[:-1].ravel()[nz]
    sign = np.sign(d)
    # Per interval: first boundary crossed, direction, start angle, dq, sample index, wheel
    # (rows of one array, so that one np.repeat spreads them over the edges).
    per = np.empty((6, nz.size))
    np.add(c[:-1].ravel()[nz], sign > 0, out=per[0])
    per[1] = sign
    per[2] = q0
    np.subtract(angles[1:].ravel()[nz], q0, out=per[3])
    per[4] = j
    per[5] = wheel
    b0, s, q0, dq, j, wheel = np.repeat(per, n_per, axis=1)
    first = np.cumsum(n_per) - n_per
    rank = np.arange(total) - np.repeat(first, n_per)           # 0, 1, 2.. within an interval
    boundary = b0 + s * rank
    # dq != 0 where a boundary was crossed; rounding can put the boundary a hair outside.
    frac = boundary * (1.0 / scale)
    frac -= q0
    frac /= dq
    np.minimum(np.maximum(frac, 0.0, out=frac), 1.0, out=frac)
    t = (j + frac) * h_us
    wheel = wheel.astype(np.intp)
    robot = wheel // wheels_per_robot
    # Sort by robot, then time (t < span by construction).
    order = np.argsort(robot * (h_us * (len(angles) + 1)) + t, kind="stable")
    # The count after the edge is the boundary going up, one less going down.
    new_count = (boundary - (s < 0)).astype(np.int64)
    if phase is not None:
        new_count -= phase[wheel]
    edges = np.zeros(total, dtype=EDGE_DTYPE)
    edges["t_us"] = ((t[order] + t0_us).astype(np.int64) & 0xFFFFFFFF)
    edges["wheel"] = wheel[order] % wheels_per_robot
    edges["ab"] = GRAY[new_count[order] & 3]
    return edges, robot[order]


class OraclePlant:
    """The numpy plant with the interface of mitotiani_sim.plant.Plant that the tests use:
    step, pose, x, wheel_speeds, wheel_angles, state_at, pose_at (and what the world uses:
    rezero_encoders, period with edge_rows, edge_robots, edge_starts, edges_address)."""

    def __init__(self, robot, initial_poses, slip: Slip = Slip(), substep_s: float = 1e-3,
                 rng: np.random.Generator | None = None, internal_ohm: np.ndarray | None = None):
        """internal_ohm: each robot's pack resistance (default: ideal packs)."""
        self.robot = robot
        self.model = MotorModel.from_robot(robot)
        self.pose = np.array(initial_poses, dtype=float)
        self.n = len(self.pose)
        self.drive = DriveTrain(self.model, 2 * self.n)
        self.internal_ohm = np.zeros(self.n) if internal_ohm is None else np.asarray(internal_ohm, float)
        self.load = np.zeros(2 * self.n)      # external shaft torque per wheel, as Plant.load
        self.slip = slip
        self.substep_us = substep_s * 1e6
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._phase = np.zeros(2 * self.n, dtype=np.int64)
        self._last = self._path = None

    @property
    def x(self) -> np.ndarray:
        return self.drive.x

    def wheel_speeds(self) -> np.ndarray:
        return (self.drive.shaft_speed / self.model.gear_ratio).reshape(self.n, 2)

    def wheel_angles(self) -> np.ndarray:
        return (self.drive.shaft_angle / self.model.gear_ratio).reshape(self.n, 2)

    def rezero_encoders(self, robot: int) -> None:
        w = slice(2 * robot, 2 * robot + 2)
        self._phase[w] = counts(self.drive.shaft_angle[w], self.robot.encoder.counts_per_motor_rev)

    def step(self, duty, t0_us: int, dt_us: int):
        k = max(1, math.ceil(dt_us / self.substep_us))
        duty = np.asarray(duty, dtype=float).ravel()
        noise = None
        if self.slip.noise:
            noise = 1.0 + self.slip.noise * self.rng.standard_normal((k, 2 * self.n))
        x0 = self.drive.x
        xs = self.drive.step(duty, dt_us, k, self.load, self.internal_ohm)
        angles = np.concatenate([x0[None, :, 2], xs[:, :, 2]], axis=0)      # (K+1, n_wheels)
        travel = np.diff(angles, axis=0)
        travel *= self.robot.geometry.wheel_radius_m / self.robot.encoder.gear_ratio * self.slip.scale
        if noise is not None:
            travel *= noise
        pose0 = self.pose
        steps, heading = arc_steps(pose0, travel[:, 0::2], travel[:, 1::2], self.robot.geometry.wheel_base_m)
        self._last = (t0_us, t0_us + dt_us, k)
        self._path = (np.concatenate([pose0[None], path_from_steps(pose0, steps, heading)], axis=0),
                      np.concatenate([x0[None], xs], axis=0))
        self.pose = final_pose(pose0, steps, heading)
        edges, robot = numpy_edges(angles, t0_us, dt_us / k, self.robot.encoder.counts_per_motor_rev, phase=self._phase)
        self.edges_address = edges.ctypes.data
        return edges, robot

    def period(self, duty, t0_us: int, dt_us: int) -> int:
        edges, robot = self.step(duty, t0_us, dt_us)
        self._edges = np.ascontiguousarray(edges)             # the firmware reads it by address
        self.edges_address = self._edges.ctypes.data
        self.edge_rows = self._edges.view(np.uint32).reshape(-1, 2)
        self.edge_robots = robot
        self.edge_starts = np.searchsorted(robot, np.arange(self.n + 1)).astype(np.intp)
        return len(edges)

    def state_at(self, t_us: float):
        if self._last is None or t_us >= self._last[1]:
            return self.pose.copy(), self.wheel_speeds(), self.wheel_angles()
        t0, t1, k = self._last
        h = (t1 - t0) / k
        j = min(max(int((t_us - t0) // h), 0), k - 1)
        f = (t_us - t0 - j * h) / h
        p0, p1 = self._path[0][j], self._path[0][j + 1]
        pose = p0 + f * (p1 - p0)
        pose[:, 2] = wrap(p0[:, 2] + f * wrap(p1[:, 2] - p0[:, 2]))
        states = self._path[1]
        s = (states[j] + f * (states[j + 1] - states[j])) / self.model.gear_ratio
        return pose, s[:, 1].reshape(self.n, 2), s[:, 2].reshape(self.n, 2)

    def pose_at(self, t_us: float) -> np.ndarray:
        return self.state_at(t_us)[0]
