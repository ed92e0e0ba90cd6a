"""DC gearmotor + H-bridge, vectorised over wheels, integrated exactly.

State per wheel (motor shaft side): armature current i [A], shaft speed w [rad/s] and shaft
angle q [rad]. With the terminal voltage V = duty * battery and a Coulomb friction torque
tf held constant over a sub-step the model is linear,

    L di/dt = V - R i - k w
    J dw/dt = k i - b w + tf          J = J_rotor + J_load / (eta N^2)
      dq/dt = w

so a zero-order-hold step is exact: x' = Phi x + Gamma u (matrix exponentials, computed
once per sub-step length). That is why the stiff electrical time constant L/R (~0.16 ms)
costs nothing: there is no Euler step to keep small. Coulomb friction is the only
non-linearity; it only changes at a zero crossing of the speed, handled by `_stick_slip`.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm

from mitotiani.robot import RobotDescription


@dataclass(frozen=True)
class MotorModel:
    """Motor-shaft parameters of one gearmotor, derived from the robot description."""

    battery_v: float
    resistance_ohm: float
    inductance_h: float
    k: float                 # back-EMF constant = torque constant
    inertia: float           # rotor + reflected load, at the motor shaft
    viscous: float
    coulomb: float
    gear_ratio: float

    @classmethod
    def from_robot(cls, robot: RobotDescription) -> "MotorModel":
        m, n = robot.motor, robot.encoder.gear_ratio
        return cls(battery_v=m.battery_v, resistance_ohm=m.resistance_ohm,
                   inductance_h=m.inductance_h, k=m.back_emf_v_s_rad,
                   inertia=m.rotor_inertia_kg_m2 + m.load_inertia_kg_m2 / (m.gear_efficiency * n * n),
                   viscous=m.viscous_n_m_s_rad, coulomb=m.coulomb_n_m, gear_ratio=n)

    # Analytic steady state, used by tests and docs (friction opposing positive motion).
    def steady_speed(self, duty: float) -> float:
        """Steady motor-shaft speed [rad/s] at a constant duty (0 if friction holds it)."""
        drive = self.k * duty * self.battery_v / self.resistance_ohm
        if abs(drive) <= self.coulomb:
            return 0.0
        return (drive - np.sign(drive) * self.coulomb) / (self.k ** 2 / self.resistance_ohm + self.viscous)

    def stall_current(self, duty: float = 1.0) -> float:
        return duty * self.battery_v / self.resistance_ohm

    def continuous(self) -> tuple[np.ndarray, np.ndarray]:
        r, l, k, j, b = self.resistance_ohm, self.inductance_h, self.k, self.inertia, self.viscous
        a = np.array([[-r / l, -k / l, 0.0], [k / j, -b / j, 0.0], [0.0, 1.0, 0.0]])
        bm = np.array([[1.0 / l, 0.0], [0.0, 1.0 / j], [0.0, 0.0]])
        return a, bm


@lru_cache(maxsize=512)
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

    def step(self, duty: np.ndarray, dt_us: int, k_steps: int) -> np.ndarray:
        """Advance by dt_us with duties held constant, in k_steps equal sub-steps.

        Returns the states at the end of every sub-step, shape (k_steps, n_wheels, 3);
        the state is left at the last one."""
        m = self.model
        stack, phi1, gam1, decay = zoh_matrices(m, int(dt_us), int(k_steps))
        # z = [i, w, q, V, tf] per wheel, so that one matmul gives every sub-step state.
        z = self._z
        z[:, :3] = self.x
        volts = z[:, 3]
        np.multiply(duty, m.battery_v, out=volts)
        np.minimum(np.maximum(volts, -m.battery_v, out=volts), m.battery_v, out=volts)  # at most the battery
        direction = np.sign(z[:, 1])
        if not direction.all():
            # At rest: friction opposes the (quasi-static) stall torque if it beats static friction.
            breakaway = (direction == 0) & (np.abs(volts) * (m.k / m.resistance_ohm) > m.coulomb)
            direction = np.where(breakaway, np.sign(volts), direction)
        np.multiply(direction, -m.coulomb, out=z[:, 4])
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
            xs[:, crossed] = _stick_slip(m, z[crossed, :3], volts[crossed], direction[crossed],
                                         phi1, gam1, decay[0], k_steps)
        self.x = xs[-1].copy()
        return xs


def _stick_slip(m: MotorModel, x: np.ndarray, volts: np.ndarray, direction: np.ndarray,
                phi_t: np.ndarray, gam_t: np.ndarray, decay1: float, k_steps: int) -> np.ndarray:
    """Sequential sub-steps for the few wheels that reach zero speed in this step: a wheel
    stops at the crossing, stays stuck while the drive torque is below Coulomb friction,
    and breaks away (either way) when it is above."""
    out = np.empty((k_steps,) + x.shape)
    x = x.copy()
    drive = m.k * volts / m.resistance_ohm
    for j in range(k_steps):
        held = direction == 0
        u = np.stack([volts, -m.coulomb * direction], axis=1)
        nxt = x @ phi_t + u @ gam_t
        i_ss = volts / m.resistance_ohm
        nxt[held, 0] = i_ss[held] + (x[held, 0] - i_ss[held]) * decay1
        nxt[held, 1:] = x[held, 1:]
        stop = ~held & (nxt[:, 1] * direction < 0)
        nxt[stop, 1] = 0.0
        x = nxt
        # Decide the friction direction of the next sub-step.
        at_rest = x[:, 1] == 0
        direction = np.where(at_rest, np.where(np.abs(drive) > m.coulomb, np.sign(drive), 0.0), np.sign(x[:, 1]))
        # A wheel stopped this sub-step only restarts if the drive beats friction.
        out[j] = x
    return out
