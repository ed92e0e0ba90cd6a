"""Formations: the paper's circle as written in eq. 13–15, exact velocities against central
differences, signal algebra, and the minimum-spacing check."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.control import formation as F, signals as S
from mitotiani.control.errors import ConfigError
from mitotiani.robot import load_robot

times = st.floats(-50.0, 50.0)
small = st.floats(-2.0, 2.0)


def central_difference(fn, t, h=1e-5):
    return (fn(t + h) - fn(t - h)) / (2 * h)


@settings(max_examples=50, deadline=None)
@given(t=times, n=st.integers(1, 9))
def test_paper_circle_is_eq_13_to_15(t, n):
    xi_d, xi_d_dot = F.paper_circle(n).reference(t)
    phi = 2 * np.pi * np.arange(n) / n        # 2π(i−1)/n, i = 1..n
    th, th_dot, r = 0.6 * t, 0.6, 0.3
    xc, yc = 0.7 * np.cos(0.2 * t), 0.7 * np.sin(0.2 * t)
    xc_dot, yc_dot = -0.14 * np.sin(0.2 * t), 0.14 * np.cos(0.2 * t)
    np.testing.assert_allclose(xi_d[:, 0], xc + r * np.cos(th + phi), atol=1e-12)
    np.testing.assert_allclose(xi_d[:, 1], yc + r * np.sin(th + phi), atol=1e-12)
    np.testing.assert_allclose(xi_d_dot[:, 0], xc_dot - r * th_dot * np.sin(th + phi), atol=1e-12)
    np.testing.assert_allclose(xi_d_dot[:, 1], yc_dot + r * th_dot * np.cos(th + phi), atol=1e-12)


def assert_velocity_is_derivative(formation, t):
    numeric = central_difference(lambda s: formation.reference(s)[0], t)
    exact = formation.reference(t)[1]
    scale = 1.0 + np.abs(formation.reference(t)[0]).max()
    np.testing.assert_allclose(exact, numeric, atol=2e-6 * scale)


@settings(max_examples=60, deadline=None)
@given(t=times, n=st.integers(2, 8), r0=st.floats(0.1, 1.0), r_amp=small, r_w=small,
       spin=small, cr=st.floats(0, 2), cw=small, phase=small, seed=st.integers(0, 1000))
def test_time_varying_planar_formation_velocity_is_exact(t, n, r0, r_amp, r_w, spin, cr, cw,
                                                         phase, seed):
    offsets = np.random.default_rng(seed).normal(size=(n, 2))
    formation = F.Formation(
        offsets,
        centre=S.circle(cr, cw, centre=(0.1, -0.2), phase=phase) + S.linear([0.0, 0.0], [0.01, 0.0]),
        orientation=S.sinusoid(1.0, spin, phase) + S.linear(0.3, spin),
        scale=S.sinusoid(r_amp, r_w, offset=r0) * S.linear(1.0, 0.01))
    assert_velocity_is_derivative(formation, t)


@settings(max_examples=40, deadline=None)
@given(t=times, d=st.integers(1, 4), n=st.integers(1, 6), w=small, seed=st.integers(0, 1000))
def test_any_dimension_with_scale_or_matrix_transform(t, d, n, w, seed):
    rng = np.random.default_rng(seed)
    offsets, amp, rate = rng.normal(size=(n, d)), rng.normal(size=(d, d)), rng.normal(size=d)
    scaled = F.Formation(offsets, centre=S.linear(np.zeros(d), rate), scale=S.sinusoid(0.5, w, 0, 1))
    assert_velocity_is_derivative(scaled, t)
    warped = F.Formation(offsets, centre=S.sinusoid(rate, w),
                         transform=S.sinusoid(amp, w, offset=np.eye(d)))
    assert_velocity_is_derivative(warped, t)
    assert warped.reference(t)[0].shape == (n, d)


@settings(max_examples=40, deadline=None)
@given(t=st.floats(-5, 5), a=small, w=small)
def test_signal_products_and_time_warps_keep_exact_derivatives(t, a, w):
    f = S.sinusoid(a, w, 0.3, offset=1.0)
    g = S.linear(0.5, 0.7) * S.sinusoid(1.0, 0.4, offset=2.0)    # positive, scalar
    for sig in (f * g, f.after(g), f - g, 3.0 - f, -g + 1.0):
        np.testing.assert_allclose(sig(t)[1], central_difference(lambda s: sig(s)[0], t),
                                   atol=1e-6 * (1 + abs(sig(t)[0])))


def test_constant_override_has_zero_rate_and_radius_rate_enters_like_eq_14():
    # r(t) = 0.3 + 0.1 t, fixed centre and angle: agent 0 at angle 0 moves outward at ṙ.
    formation = F.circle_formation(4, S.linear(0.3, 0.1))
    xi_d, xi_d_dot = formation.reference(2.0)
    np.testing.assert_allclose(xi_d[0], [0.5, 0.0])
    np.testing.assert_allclose(xi_d_dot[0], [0.1, 0.0])


def test_paper_circle_respects_the_robot_footprint():
    body = load_robot().geometry.body_radius_m
    closest = F.check_spacing(F.paper_circle(4), 2 * body, horizon_s=40.0)
    assert closest == pytest.approx(0.3 * np.sqrt(2))


def test_formation_that_collapses_is_refused_with_robots_and_time():
    # Radius 0.3 cos(t): the circle shrinks to a point at t = π/2.
    formation = F.circle_formation(4, S.sinusoid(0.3, 1.0, np.pi / 2))
    with pytest.raises(ConfigError) as err:
        F.check_spacing(formation, 0.12, horizon_s=5.0, dt_s=0.01)
    assert err.value.key == "formation"
    assert "closer than the minimum 0.12 m" in err.value.reason
    t = float(err.value.reason.split("t = ")[1].split(" s")[0])
    assert 1.0 < t < np.pi / 2      # first sample where 0.3√2|cos t| < 0.12


def test_two_robots_on_the_same_point_are_named():
    formation = F.Formation([[0, 0], [1, 0], [2, 0], [1, 0]])
    with pytest.raises(ConfigError, match="robots 1 and 3 are 0 m apart at t = 0.000 s"):
        F.check_spacing(formation, 0.1, horizon_s=0.0)


def test_spacing_for_many_robots_uses_the_tree_and_finds_the_pair():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-10, 10, (2000, 2))
    pts[1234] = pts[17] + [0.001, 0.0]
    dist, i, j = F.closest_pair(pts)
    assert {i, j} == {17, 1234} and dist == pytest.approx(0.001)


@pytest.mark.parametrize("kwargs, key", [
    (dict(offsets=[[0, 0], [1]]), "formation.offsets"),
    (dict(offsets=[[0, np.nan], [1, 0]]), "formation.offsets"),
    (dict(offsets=[[0, 0, 0], [1, 0, 0]], orientation=0.5), "formation.orientation"),
    (dict(offsets=[[0, 0], [1, 0]], centre=[0, 0, 0]), "formation.centre"),
    (dict(offsets=[[0, 0], [1, 0]], scale=[1, 1]), "formation.scale"),
    (dict(offsets=[[0, 0], [1, 0]], transform=np.eye(3)), "formation.transform"),
    (dict(offsets=[[0, 0], [1, 0]], transform=np.eye(2), scale=2.0), "formation.transform"),
])
def test_bad_formations_are_refused_naming_the_key(kwargs, key):
    with pytest.raises(ConfigError) as err:
        F.Formation(**kwargs)
    assert err.value.key == key
