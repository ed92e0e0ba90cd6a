"""DDR mapping: eq. 11 and 12 inverted and re-applied, saturation, and the kinematics."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import solve_ivp
from bitwise import bits

from mitotiani.control import ddr
from mitotiani.robot import load_robot

GEOM = ddr.DdrGeometry.from_robot()
speeds = arrays(float, st.integers(1, 20).map(lambda n: (n, 2)), elements=st.floats(-3, 3))


def poses_for(u, seed):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-2, 2, (len(u), 2)), rng.uniform(-np.pi, np.pi, len(u))])


def test_geometry_comes_from_the_robot_description():
    robot = load_robot()
    assert GEOM.wheel_radius_m == robot.geometry.wheel_radius_m
    assert GEOM.wheel_base_m == robot.geometry.wheel_base_m
    assert GEOM.control_point_m == robot.geometry.control_point_m
    assert GEOM.max_wheel_speed_rad_s == robot.limits.max_wheel_speed_rad_s


@settings(max_examples=60, deadline=None)
@given(u=speeds, seed=st.integers(0, 10**6), ell=st.floats(0.01, 0.2) | st.floats(-0.2, -0.01))
def test_point_velocity_to_wheels_and_back_round_trips(u, seed, ell):
    pose = poses_for(u, seed)
    v, omega = ddr.unicycle_from_point_velocity(u, pose[:, 2], ell)
    np.testing.assert_allclose(ddr.point_velocity_from_unicycle(v, omega, pose[:, 2], ell), u,
                               atol=1e-12)
    w_l, w_r = ddr.wheels_from_unicycle(v, omega, GEOM.wheel_radius_m, GEOM.wheel_base_m)
    v2, omega2 = ddr.unicycle_from_wheels(w_l, w_r, GEOM.wheel_radius_m, GEOM.wheel_base_m)
    np.testing.assert_allclose(v2, v, atol=1e-12)
    np.testing.assert_allclose(omega2, omega, atol=1e-10)


def test_wheel_equations_are_eq_12():
    w_l, w_r = ddr.wheels_from_unicycle(np.array([0.2]), np.array([1.5]), 0.02, 0.1)
    assert w_l[0] == pytest.approx((2 * 0.2 - 1.5 * 0.1) / (2 * 0.02))
    assert w_r[0] == pytest.approx((2 * 0.2 + 1.5 * 0.1) / (2 * 0.02))


@settings(max_examples=60, deadline=None)
@given(u=speeds, seed=st.integers(0, 10**6))
def test_saturation_bounds_wheels_and_keeps_curvature_and_direction(u, seed):
    pose = poses_for(u, seed)
    mapper = ddr.DdrMapper(GEOM)
    cmd = mapper.wheels(pose, u)
    limit = GEOM.max_wheel_speed_rad_s
    assert np.all(np.abs(cmd.left) <= limit * (1 + 1e-12))
    assert np.all(np.abs(cmd.right) <= limit * (1 + 1e-12))
    assert np.all((cmd.scale > 0) & (cmd.scale <= 1))
    v, omega = ddr.unicycle_from_point_velocity(u, pose[:, 2], GEOM.control_point_m)
    v_s, omega_s = ddr.unicycle_from_wheels(cmd.left, cmd.right, GEOM.wheel_radius_m,
                                            GEOM.wheel_base_m)
    # Same curvature: (v, ω) and the saturated (v_s, ω_s) are parallel with a positive factor.
    np.testing.assert_allclose(v * omega_s - omega * v_s, 0.0, atol=1e-9)
    np.testing.assert_allclose(v_s, cmd.scale * v, atol=1e-12)
    np.testing.assert_allclose(mapper.point_velocity(pose, cmd.left, cmd.right),
                               cmd.scale[:, None] * u, atol=1e-12)
    # Unsaturated robots get exactly what was asked; saturated ones hit the limit.
    peak = np.maximum(np.abs(cmd.left), np.abs(cmd.right))
    np.testing.assert_allclose(peak[cmd.saturated], limit)
    assert np.all(cmd.scale[peak < limit * (1 - 1e-9)] == 1.0)


def test_zero_command_gives_zero_wheels():
    cmd = ddr.DdrMapper(GEOM).wheels(np.zeros((3, 3)), np.zeros((3, 2)))
    assert np.all(cmd.left == 0) and np.all(cmd.right == 0) and np.all(cmd.scale == 1)


def test_integrated_unicycle_moves_its_control_point_with_the_command():
    # Eq. 10 integrated with (v, ω) from eq. 11 inverted: P must follow ṗ = u(t) exactly.
    ell = GEOM.control_point_m
    u_of_t = lambda t: np.array([[0.1 * np.cos(t), 0.05 + 0.1 * np.sin(2 * t)]])

    def rhs(t, q):
        v, omega = ddr.unicycle_from_point_velocity(u_of_t(t), q[2:3], ell)
        return [v[0] * np.cos(q[2]), v[0] * np.sin(q[2]), omega[0]]

    q0 = np.array([0.2, -0.1, 0.7])
    sol = solve_ivp(rhs, (0, 5), q0, rtol=1e-11, atol=1e-12, dense_output=True)
    p_start = ddr.control_point(q0[None, :], ell)[0]
    for t in (1.0, 2.5, 5.0):
        p = ddr.control_point(sol.sol(t)[None, :], ell)[0]
        travelled = np.array([np.sin(t), 0.05 * t + 0.05 * (1 - np.cos(2 * t))]) * [0.1, 1]
        np.testing.assert_allclose(p - p_start, travelled, atol=1e-8)


def test_control_point_is_ell_ahead_along_the_heading():
    pose = np.array([[1.0, 2.0, np.pi / 2], [0.0, 0.0, np.pi]])
    np.testing.assert_allclose(ddr.control_point(pose, 0.05), [[1.0, 2.05], [-0.05, 0.0]],
                               atol=1e-15)


@pytest.mark.parametrize("field, value", [("control_point_m", 0.0),
                                          ("wheel_radius_m", -0.01),
                                          ("max_wheel_speed_rad_s", 0.0)])
def test_unusable_geometry_is_refused(field, value):
    kwargs = dict(wheel_radius_m=0.02, wheel_base_m=0.1, control_point_m=0.05,
                  max_wheel_speed_rad_s=20.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        ddr.DdrGeometry(**kwargs)


_speeds = st.one_of(st.floats(-40.0, 40.0), st.floats(allow_nan=True, allow_infinity=True))


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 8).flatmap(lambda n: st.tuples(
    st.lists(st.tuples(_speeds, _speeds), min_size=n, max_size=n),
    st.lists(st.floats(1e-3, 0.1), min_size=n, max_size=n),
    st.lists(st.floats(1e-2, 1.0), min_size=n, max_size=n))))
def test_unicycle_of_wheel_rows_is_numpy_bit_for_bit(case):
    rows, radius, base = case
    w = np.array(rows, float).reshape(-1, 2)
    with np.errstate(all="ignore"):
        v, omega = ddr.unicycle_from_wheels(w[:, 0], w[:, 1], np.array(radius), np.array(base))
    got_v, got_omega = ddr.unicycle_from_wheel_rows(rows, radius, base)
    assert bits(got_v) == bits(v)
    assert bits(got_omega) == bits(omega)
