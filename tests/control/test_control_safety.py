"""The safety filter (control/safety.py) on its own: untouched when nothing binds, and every
barrier non-decreasing to first order (ḣ + γh ≥ −tol) after it, within the wheel limits."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani.control.ddr import DdrGeometry, saturate_wheels, unicycle_from_point_velocity, \
    wheels_from_unicycle
from mitotiani.control.safety import SafetyFilter

G = DdrGeometry.from_robot()
BODY = 0.06
W, H = 4.13, 2.32
TOL = 1e-5


def make(n: int, **kw) -> SafetyFilter:
    kw = {"workspace": (W, H), "margin": 0.03, "gamma": 4.0, **kw}
    return SafetyFilter(BODY, np.full(n, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                        G.max_wheel_speed_rad_s, **kw)


def points(pose: np.ndarray) -> np.ndarray:
    return pose[:, :2] + G.control_point_m * np.column_stack([np.cos(pose[:, 2]), np.sin(pose[:, 2])])


def executed(pose: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The point velocity the DDR mapping really gives u (after its wheel saturation)."""
    v, om = unicycle_from_point_velocity(u, pose[:, 2], G.control_point_m)
    wl, wr = wheels_from_unicycle(v, om, G.wheel_radius_m, G.wheel_base_m)
    _, _, k = saturate_wheels(wl, wr, G.max_wheel_speed_rad_s)
    return u * k[:, None]


def test_nothing_binds_the_command_is_returned_exactly():
    pose = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, np.pi], [0.0, 0.8, 0.3]])
    u = np.array([[0.1, 0.02], [-0.1, 0.0], [0.05, -0.05]])
    res = make(3)(pose, points(pose), u)
    assert res.u is u and not res.changed.any() and res.solved


def test_head_on_commands_are_slowed_to_the_barrier():
    pose = np.array([[-0.2, 0.0, 0.0], [0.2, 0.0, np.pi]])
    u = np.array([[0.3, 0.0], [-0.3, 0.0]])
    f = make(2)
    res = f(pose, points(pose), u)
    assert res.changed.all()
    d, h = f.pair_terms(points(pose), np.array([[0, 1]]))
    assert -2 * d[0] @ (res.u[0] - res.u[1]) <= f.gamma * h[0] + TOL


def test_the_derived_sensing_radius_is_where_no_pair_can_bind():
    f = make(2)
    p = np.array([[0.0, 0.0], [f.sensing_radius, 0.0]])
    d, h = f.pair_terms(p, np.array([[0, 1]]))
    # Both points at full speed straight at each other: −2dᵀ(u_i − u_j) = 4‖d‖u_max.
    assert 4 * np.linalg.norm(d[0]) * f.u_max <= f.gamma * h[0] * (1 + 1e-12)


def test_a_robot_driven_at_the_wall_stops_inside():
    f = make(1)
    pose = np.array([[W / 2 - 0.3, 0.0, 0.0]])
    dt = 1 / 30
    for _ in range(300):
        u = f(pose, points(pose), np.array([[0.5, 0.0]])).u
        u = executed(pose, u)
        pose[:, :2] += u * dt                   # the control point is a single integrator;
    edge = points(pose)[0, 0] + BODY + G.control_point_m   # its disc holds the body
    assert edge <= W / 2 - f.margin + 1e-6
    assert abs(u[0, 0]) < 1e-3


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 12), st.integers(0, 2**31 - 1))
def test_every_barrier_is_non_decreasing_to_first_order(n: int, seed: int):
    rng = np.random.default_rng(seed)
    f = make(n)
    # Random poses in a crowded patch, kept where every barrier holds (h >= 0 and inside).
    pose = np.zeros((0, 3))
    while len(pose) < n:
        cand = np.r_[rng.uniform([-W / 2 + 0.2, -H / 2 + 0.2], [-W / 2 + 1.4, -H / 2 + 1.1]),
                     rng.uniform(-np.pi, np.pi)]
        trial = np.vstack([pose, cand])
        pairs = np.array([[i, len(trial) - 1] for i in range(len(pose))], int).reshape(-1, 2)
        g = make(len(trial))
        _, h = g.pair_terms(points(trial), pairs)
        lo, hi = g.wall_bounds(points(trial))
        if (h >= 0).all() and (hi[-1] >= 0).all() and (lo[-1] <= 0).all():
            pose = trial
    u_nom = rng.normal(0, 0.4, (n, 2))
    res = f(pose, points(pose), u_nom)
    assert res.solved
    u = executed(pose, res.u)
    p = points(pose)
    allpairs = np.array([(i, j) for i in range(n) for j in range(i + 1, n)])
    d, h = f.pair_terms(p, allpairs)
    hdot = 2 * np.einsum("ij,ij->i", d, u[allpairs[:, 0]] - u[allpairs[:, 1]])
    assert (hdot + f.gamma * h >= -TOL).all()
    lo, hi = f.wall_bounds(p)
    assert (u >= lo - TOL).all() and (u <= hi + TOL).all()
    # Robots in no group with a violated barrier keep their command bit for bit.
    assert np.array_equal(res.u[~res.changed], u_nom[~res.changed])


def test_a_robot_that_stands_still_is_avoided_not_steered():
    f = make(2)
    pose = np.array([[-0.2, 0.0, 0.0], [0.2, 0.0, np.pi]])
    u = np.array([[0.3, 0.0], [0.0, 0.0]])
    res = f(pose, points(pose), u, fixed=np.array([False, True]))
    assert np.array_equal(res.changed, [True, False]) and np.allclose(res.u[1], 0.0, atol=1e-9)
    d, h = f.pair_terms(points(pose), np.array([[0, 1]]))
    assert -2 * d[0] @ res.u[0] <= f.gamma * h[0] + TOL
