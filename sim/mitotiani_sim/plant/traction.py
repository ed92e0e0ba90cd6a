"""A tyre on the floor, as torques at the motor shaft for kernel.motors: its rolling
resistance (a friction torque of the wheel) and, when a contact holds or pushes the body,
the floor's sliding friction on the tyre (an external load). docs/simulator.md, "Tyres".

Each wheel carries the weight of the mass share the plant already moves with it
(motor.load_inertia_kg_m2 = m R^2), so the normal force is g J_load / R^2."""
from __future__ import annotations

import numpy as np

from mitotiani.robot import RobotDescription

G = 9.80665            # m/s^2


def wheel_load_n(robot: RobotDescription) -> float:
    """Normal force [N] on one wheel: the weight of its mass share."""
    return G * robot.motor.load_inertia_kg_m2 / robot.geometry.wheel_radius_m ** 2


def start_traction(robot: RobotDescription) -> tuple[float, float]:
    """(needed, available) [N] at one tyre when a wheel starts from rest at full duty:
    the force that accelerates its mass share with the wheel (the motor's stall torque
    less its friction over the shaft inertia, rotor and reflected share), and mu N. The
    plant rolls free wheels without slip, which holds while needed <= available."""
    m, gear = robot.motor, robot.encoder.gear_ratio
    inertia = m.rotor_inertia_kg_m2 + m.load_inertia_kg_m2 / (m.gear_efficiency * gear * gear)
    stall = m.back_emf_v_s_rad * m.battery_v / m.resistance_ohm - m.coulomb_n_m
    wheel_accel = max(stall, 0.0) / inertia / gear
    needed = m.load_inertia_kg_m2 * wheel_accel / robot.geometry.wheel_radius_m
    return needed, robot.tyre.floor_friction * wheel_load_n(robot)


def at_shaft(wheel_torque, gear_ratio: float, efficiency):
    """A torque at the wheel as the motor feels it through the gearbox (the plant's one
    efficiency for both directions, as for the reflected inertia)."""
    return wheel_torque / (gear_ratio * efficiency)


def slip_loads(shift_long: np.ndarray, period_s: float, capacity: np.ndarray,
               slip_gain: np.ndarray) -> np.ndarray:
    """Shaft loads (k, 2) of k robots' wheels whose bodies the contacts moved shift_long
    (k,) [m] along their headings from where the wheels took them over the last period.

    The tyres slid on the floor by as much, at shift_long / period_s: kinetic friction
    mu N opposes the slide, i.e. pushes the rim the way the body was moved, a torque
    capacity = mu N R (at the shaft) on the wheel. The load acts over the next period (one
    period late), so below a slide speed v0 = mu N R^2 T / J (J: the wheel's inertia at the
    wheel) it is proportional: the largest gain that the late load brings to rest in one
    period instead of flipping it every period (slip_gain = J / (mu N R^2))."""
    ratio = shift_long[:, None] * (slip_gain / (period_s * period_s))
    return capacity * np.clip(ratio, -1.0, 1.0)
