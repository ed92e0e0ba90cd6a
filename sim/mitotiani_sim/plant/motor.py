"""DC gearmotor + H-bridge: the model and its exact sub-step (kernel.motors runs it).

State per wheel (motor shaft side): armature current i [A], shaft speed w [rad/s] and shaft
angle q [rad]. With the terminal voltage V = duty * V_pack and a torque tf (Coulomb friction
plus any external load) held constant over a sub-step the model is linear,

    L di/dt = V - R i - k w
    J dw/dt = k i - b w + tf          J = J_rotor + J_load / (eta N^2)
      dq/dt = w

V_pack is the robot's pack after its sag under both motors' current, solved each sub-step
from the wheels' speeds (kernel.motors; battery_v is its EMF).

so a zero-order-hold step is exact: x' = Phi x + Gamma u (matrix exponentials, computed
once per sub-step length). That is why the stiff electrical time constant L/R (~0.16 ms)
costs nothing: there is no Euler step to keep small. Coulomb friction is the only
non-linearity; it only changes at a zero crossing of the speed (stick-slip, kernel.motors).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm

from mitotiani.robot import Motor, RobotDescription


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
    def from_robot(cls, robot: RobotDescription) -> MotorModel:
        return cls.from_motor(robot.motor, robot.encoder.gear_ratio)

    @classmethod
    def from_motor(cls, m: Motor, n: float) -> MotorModel:
        """From a [motor] section (described or as built) and the gear ratio n."""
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
def zoh_step(model: MotorModel, dt_us: int, k_steps: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(Phi^T, Gamma^T, locked-rotor current decay) of one of the k_steps equal sub-steps
    of dt_us: the row-vector form [i, w, q] @ Phi^T + [V, tf] @ Gamma^T is the next state."""
    a, b = model.continuous()
    h = dt_us * 1e-6 / k_steps
    aug = np.zeros((5, 5))
    aug[:3, :3], aug[:3, 3:] = a * h, b * h
    e = expm(aug)
    phi, gam = e[:3, :3], e[:3, 3:]
    # Electrical-only decay for a wheel held by static friction (w = 0, q fixed).
    decay = float(np.exp(-model.resistance_ohm / model.inductance_h * h))
    return phi.T.copy(), gam.T.copy(), decay
