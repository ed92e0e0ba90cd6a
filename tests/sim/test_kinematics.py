"""Differential-drive kinematics of the compiled plant (kernel.bodies): exact arcs."""
import numpy as np
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from mitotiani_sim.plant import Plant, kernel

from .plant_oracle import arc_pose

speeds = st.floats(-0.5, 0.5)


def integrate_arcs(pose, d_left, d_right, base):
    """kernel.bodies for ground travel d_left, d_right (K, n) per sub-step: the path (K+1, n, 3)."""
    k, n = d_left.shape
    states = np.zeros((k + 1, 2 * n, 3))
    states[1:, 0::2, 2], states[1:, 1::2, 2] = np.cumsum(d_left, axis=0), np.cumsum(d_right, axis=0)
    path, pose = np.empty((k + 1, n, 3)), pose.copy()
    kernel.bodies(states, pose, np.ones(2 * n), np.ones((k, 2 * n)), np.full(n, 0.5 / base), k, path)
    path[-1] = pose                            # the final pose, heading wrapped
    return path
turns = st.floats(-8.0, 8.0)


@settings(max_examples=40, deadline=None)
@given(v=speeds, w=turns, th=st.floats(-3.1, 3.1), k=st.integers(1, 50))
def test_constant_v_w_gives_the_exact_arc_for_any_step_count(v, w, th, k):
    base, t = 0.1, 0.7
    pose = np.array([[0.2, -0.3, th]])
    ds, dth = v * t / k, w * t / k
    d_left = np.full((k, 1), ds - dth * base / 2)
    d_right = np.full((k, 1), ds + dth * base / 2)
    got = integrate_arcs(pose, d_left, d_right, base)[-1]
    np.testing.assert_allclose(got, arc_pose(pose, np.array([v]), np.array([w]), t), atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(v=speeds, w=turns)
def test_closed_form_arc_agrees_with_ode_solver(v, w):
    pose = np.array([0.1, 0.2, 0.3])
    sol = solve_ivp(lambda _, s: [v * np.cos(s[2]), v * np.sin(s[2]), w], (0, 1.3), pose,
                    rtol=1e-11, atol=1e-12)
    ref = sol.y[:, -1]
    got = arc_pose(pose, v, w, 1.3)
    np.testing.assert_allclose(got[:2], ref[:2], atol=1e-8)
    assert abs(np.angle(np.exp(1j * (got[2] - ref[2])))) < 1e-8


def test_plant_at_steady_wheel_speeds_follows_the_arc(robot):
    plant = Plant(robot, np.array([[0.0, 0.0, 0.5], [1.0, 1.0, -2.0]]))
    duty = np.array([[0.5, 0.7], [0.6, 0.6]])
    t = 0
    for _ in range(300):                       # 3 s: steady state reached (~20 mechanical time constants)
        plant.step(duty, t, 10_000)
        t += 10_000
    start, w = plant.pose.copy(), plant.wheel_speeds()
    for _ in range(50):
        plant.step(duty, t, 10_000)
        t += 10_000
    r, base = robot.geometry.wheel_radius_m, robot.geometry.wheel_base_m
    v, om = r * w.mean(axis=1), r * (w[:, 1] - w[:, 0]) / base
    np.testing.assert_allclose(plant.pose, arc_pose(start, v, om, 0.5), atol=1e-9)
