"""The simulator's gearmotors (the compiled plant) against closed-form and independently
integrated solutions."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from mitotiani_sim.plant import MotorModel, Plant

from .conftest import robot_with


def settle_s(m):
    """Twenty mechanical time constants (J R / k^2, rotor plus reflected load): steady to ~1e-9."""
    return 20 * m.inertia * m.resistance_ohm / m.k ** 2


def wheels(robot, robots=1, substep_s=1e-3):
    """The plant of `robots` robots at the origin: its wheels are the motors under test."""
    return Plant(robot, np.zeros((robots, 3)), substep_s=substep_s)


def step(plant, duty, step_us):
    """One plant step at `duty` on every wheel; the shaft speeds (K, n_wheels) at the end of
    each of its K sub-steps."""
    t0 = plant._last[1] if plant._last else 0
    plant.step(np.full((plant.n, 2), duty), t0, step_us)
    k = plant._last[2]
    inside = [plant.state_at(t0 + j * step_us / k)[1].ravel() * plant.model.gear_ratio for j in range(1, k)]
    return np.array(inside + [plant.x[:, 1].copy()])


def run(robot, duty, seconds, step_us=10_000, robots=1, x0=None):
    plant = wheels(robot, robots)
    if x0 is not None:
        plant.x[0] = x0
    for _ in range(int(round(seconds * 1e6 / step_us))):
        step(plant, duty, step_us)
    return plant


@settings(max_examples=15, deadline=None)
@given(duty=st.floats(0.15, 1.0))
def test_steady_speed_matches_analytic(robot, duty):
    m = MotorModel.from_robot(robot)
    # k i = b w + tau_c with i = (V - k w) / R, solved by hand for w:
    v = duty * m.battery_v
    expected = (m.k * v / m.resistance_ohm - m.coulomb) / (m.k ** 2 / m.resistance_ohm + m.viscous)
    plant = run(robot, duty, settle_s(m))
    assert plant.x[0, 1] == pytest.approx(expected, rel=1e-6)
    assert plant.x[0, 0] == pytest.approx((v - m.k * expected) / m.resistance_ohm, rel=1e-6)


def test_no_load_speed_and_negative_duty_are_symmetric(robot):
    m = MotorModel.from_robot(robot)
    fwd, rev = run(robot, 1.0, settle_s(m)), run(robot, -1.0, settle_s(m))
    assert fwd.x[0, 1] == pytest.approx(m.steady_speed(1.0), rel=1e-6)
    assert rev.x[0, 1] == pytest.approx(-fwd.x[0, 1], rel=1e-9)
    # Reference robot: ~21 rad/s at the wheel with no load at 7.4 V.
    assert 15 < m.steady_speed(1.0) / m.gear_ratio < 30


def test_stall_current_and_exact_electrical_time_constant():
    # Friction stronger than the stall torque: the rotor stays locked, only L and R act.
    locked = robot_with(coulomb_n_m=1.0)
    m = MotorModel.from_robot(locked)
    tau = m.inductance_h / m.resistance_ohm
    plant = wheels(locked, substep_s=0.01)                # every step below is one sub-step
    step(plant, 1.0, int(round(tau * 1e6)))               # ONE step of one time constant
    i_tau = m.battery_v / m.resistance_ohm * (1 - np.exp(-round(tau * 1e6) * 1e-6 / tau))
    assert plant.x[0, 0] == pytest.approx(i_tau, rel=1e-9)
    step(plant, 1.0, 10_000)
    assert plant.x[0, 0] == pytest.approx(m.stall_current(1.0), rel=1e-9)
    assert plant.x[0, 1] == 0 and plant.x[0, 2] == 0


def test_transient_matches_stiff_ode_solver(robot):
    m = MotorModel.from_robot(robot)
    duty = 0.6
    v = duty * m.battery_v

    def f(_, x):
        i, w, _q = x
        return [(v - m.resistance_ohm * i - m.k * w) / m.inductance_h,
                (m.k * i - m.viscous * w - m.coulomb * np.sign(w)) / m.inertia, w]

    # Start already moving so that Coulomb friction has a constant sign, as in the solver.
    x0 = [0.0, 50.0, 0.0]
    ref = solve_ivp(f, (0, 0.08), x0, method="Radau", rtol=1e-10, atol=1e-10, t_eval=[0.08])
    plant = run(robot, duty, 0.08, x0=x0)
    np.testing.assert_allclose(plant.x[0], ref.y[:, -1], rtol=1e-6, atol=1e-9)


def test_braking_wheel_stops_and_stays_stopped(robot):
    plant = run(robot, 0.8, 0.5, robots=2)
    angles = []
    for _ in range(60):
        step(plant, 0.0, 10_000)
        angles.append(plant.x[:, 2].copy())
    assert np.all(plant.x[:, 1] == 0.0)
    assert np.all(np.diff(np.array(angles), axis=0) >= 0)   # never rolls backwards


def test_reversal_passes_through_zero_and_reaches_opposite_speed(robot):
    m = MotorModel.from_robot(robot)
    plant = run(robot, 0.7, 0.5)
    speeds = []
    for _ in range(int(settle_s(m) / 0.01) + 1):
        speeds.extend(step(plant, -0.7, 10_000)[:, 0])
    assert min(speeds) == pytest.approx(-m.steady_speed(0.7), rel=1e-4)
    assert plant.x[0, 1] == pytest.approx(-m.steady_speed(0.7), rel=1e-4)


def test_duty_below_static_friction_does_not_move(robot):
    m = MotorModel.from_robot(robot)
    threshold = m.coulomb * m.resistance_ohm / (m.k * m.battery_v)
    held = run(robot, 0.9 * threshold, 0.3)
    moved = run(robot, 1.2 * threshold, 0.3)
    assert held.x[0, 1] == 0 and held.x[0, 2] == 0
    assert moved.x[0, 1] > 0
