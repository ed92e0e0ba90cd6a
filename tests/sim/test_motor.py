"""The gearmotor model against closed-form and independently integrated solutions."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from mitotiani_sim.plant import DriveTrain, MotorModel

from .conftest import robot_with


def settle_s(m):
    """Twenty mechanical time constants (J R / k^2, rotor plus reflected load): steady to ~1e-9."""
    return 20 * m.inertia * m.resistance_ohm / m.k ** 2


def run(model, duty, seconds, step_us=10_000, k=10, wheels=1, x0=None):
    drive = DriveTrain(model, wheels)
    if x0 is not None:
        drive.x[:] = x0
    for _ in range(int(round(seconds * 1e6 / step_us))):
        drive.step(np.full(wheels, duty), step_us, k)
    return drive


@settings(max_examples=15, deadline=None)
@given(duty=st.floats(0.15, 1.0))
def test_steady_speed_matches_analytic(robot, duty):
    m = MotorModel.from_robot(robot)
    # k i = b w + tau_c with i = (V - k w) / R, solved by hand for w:
    v = duty * m.battery_v
    expected = (m.k * v / m.resistance_ohm - m.coulomb) / (m.k ** 2 / m.resistance_ohm + m.viscous)
    drive = run(m, duty, settle_s(m))
    assert drive.shaft_speed[0] == pytest.approx(expected, rel=1e-6)
    assert drive.current[0] == pytest.approx((v - m.k * expected) / m.resistance_ohm, rel=1e-6)


def test_no_load_speed_and_negative_duty_are_symmetric(robot):
    m = MotorModel.from_robot(robot)
    fwd, rev = run(m, 1.0, settle_s(m)), run(m, -1.0, settle_s(m))
    assert fwd.shaft_speed[0] == pytest.approx(m.steady_speed(1.0), rel=1e-6)
    assert rev.shaft_speed[0] == pytest.approx(-fwd.shaft_speed[0], rel=1e-9)
    # Reference robot: ~21 rad/s at the wheel with no load at 7.4 V.
    assert 15 < m.steady_speed(1.0) / m.gear_ratio < 30


def test_stall_current_and_exact_electrical_time_constant():
    # Friction stronger than the stall torque: the rotor stays locked, only L and R act.
    m = MotorModel.from_robot(robot_with(coulomb_n_m=1.0))
    tau = m.inductance_h / m.resistance_ohm
    drive = DriveTrain(m, 1)
    drive.step(np.ones(1), int(round(tau * 1e6)), 1)      # ONE step of one time constant
    i_tau = m.battery_v / m.resistance_ohm * (1 - np.exp(-round(tau * 1e6) * 1e-6 / tau))
    assert drive.current[0] == pytest.approx(i_tau, rel=1e-9)
    drive.step(np.ones(1), 10_000, 1)
    assert drive.current[0] == pytest.approx(m.stall_current(1.0), rel=1e-9)
    assert drive.shaft_speed[0] == 0 and drive.shaft_angle[0] == 0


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
    drive = run(m, duty, 0.08, x0=x0)
    np.testing.assert_allclose(drive.x[0], ref.y[:, -1], rtol=1e-6, atol=1e-9)


def test_braking_wheel_stops_and_stays_stopped(robot):
    m = MotorModel.from_robot(robot)
    drive = run(m, 0.8, 0.5, wheels=3)
    angles = []
    for _ in range(60):
        drive.step(np.zeros(3), 10_000, 10)
        angles.append(drive.shaft_angle.copy())
    assert np.all(drive.shaft_speed == 0.0)
    assert np.all(np.diff(np.array(angles), axis=0) >= 0)   # never rolls backwards


def test_reversal_passes_through_zero_and_reaches_opposite_speed(robot):
    m = MotorModel.from_robot(robot)
    drive = run(m, 0.7, 0.5)
    speeds = []
    for _ in range(int(settle_s(m) / 0.01) + 1):
        xs = drive.step(np.full(1, -0.7), 10_000, 10)
        speeds.extend(xs[:, 0, 1])
    assert min(speeds) == pytest.approx(-m.steady_speed(0.7), rel=1e-4)
    assert drive.shaft_speed[0] == pytest.approx(-m.steady_speed(0.7), rel=1e-4)


def test_duty_below_static_friction_does_not_move(robot):
    m = MotorModel.from_robot(robot)
    threshold = m.coulomb * m.resistance_ohm / (m.k * m.battery_v)
    held = run(m, 0.9 * threshold, 0.3)
    moved = run(m, 1.2 * threshold, 0.3)
    assert held.shaft_speed[0] == 0 and held.shaft_angle[0] == 0
    assert moved.shaft_speed[0] > 0
