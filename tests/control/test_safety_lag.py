"""The safety filter with its model of the loop's lag (control/safety.py, docs/safety.md
"The lag"): commands the wheels' slew can reach, barriers robust to what the model leaves
out, exact pass-through, and every row that can bind in the QP."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani.control.ddr import DdrGeometry
from mitotiani.control.safety import SafetyFilter
from mitotiani.robot import load_robot

G = DdrGeometry.from_robot()
BODY = load_robot().geometry.body_radius_m
FPS = 30.0
SLEW = G.wheel_radius_m * load_robot().limits.max_wheel_accel_rad_s2 / FPS
W, H = 4.13, 2.32
TOL = 1e-6


def make(n: int) -> SafetyFilter:
    return SafetyFilter(BODY, np.full(n, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                        G.max_wheel_speed_rad_s, workspace=(W, H), margin=0.05, gamma=2.0,
                        lead_s=0.04 + 1 / FPS, slew_per_frame=SLEW, period_s=1 / FPS)


def points(pose):
    return pose[:, :2] + G.control_point_m * np.column_stack([np.cos(pose[:, 2]), np.sin(pose[:, 2])])


def spread(rng, n: int) -> np.ndarray:
    """n poses in a crowded patch, axle centres D + 2ℓ apart: every barrier holds."""
    f = make(1)
    spacing, inset = f.start_clearance()
    pose = np.zeros((0, 3))
    while len(pose) < n:
        c = np.r_[rng.uniform(-W / 2 + inset, -W / 2 + inset + 2.0),
                  rng.uniform(-H / 2 + inset, -H / 2 + inset + 1.4), rng.uniform(-np.pi, np.pi)]
        if not len(pose) or np.hypot(*(pose[:, :2] - c[:2]).T).min() >= spacing:
            pose = np.vstack([pose, c])
    return pose


def test_far_apart_robots_keep_their_command_bit_for_bit():
    f = make(3)
    pose = np.array([[-1.5, 0.0, 0.0], [1.5, 0.0, np.pi], [0.0, 0.8, 0.3]])
    for _ in range(5):              # slow commands the wheels reach: nothing binds
        u = np.array([[0.02, 0.0], [-0.02, 0.0], [0.0, 0.01]])
        res = f(pose, points(pose), u)
        assert res.u is u and not res.changed.any()


def test_a_command_asks_only_what_the_slew_reaches():
    f = make(2)
    # Head on, from rest, near enough that even the slewed first step breaks the barrier.
    pose = np.array([[-0.2, 0.0, 0.0], [0.2, 0.0, np.pi]])
    u = np.array([[0.4, 0.0], [-0.4, 0.0]])
    lo, hi = f.reach()
    res = f(pose, points(pose), u)
    assert res.changed.all()
    rims = f.rims(pose, res.u)
    assert (rims >= lo - TOL).all() and (rims <= hi + TOL).all()
    # The model takes the step the firmware's slew takes: a·T at most.
    assert np.abs(f.rim).max() <= SLEW + 1e-12


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 10), st.integers(0, 2**31 - 1), st.integers(0, 6))
def test_every_row_holds_after_any_history(n: int, seed: int, frames: int):
    """After some frames of random commands (a random wheel state), the command the robots
    get keeps every pair and wall barrier to first order (ḣ ≥ −γh + allowance), or makes
    none worse where no reachable command can, including the rows the QP left out, and a
    changed one needs no more than the slew reaches."""
    rng = np.random.default_rng(seed)
    pose = spread(rng, n)
    f = make(n)
    for _ in range(frames):
        f(pose, points(pose), rng.normal(0, 0.3, (n, 2)))
    u_nom = rng.normal(0, 0.4, (n, 2))
    lo, hi = f.reach()
    last, rim = f._last_rim.copy(), f.rim.copy()
    res = f(pose, points(pose), u_nom)
    if not res.solved:                  # nothing the wheels reach satisfies every row
        return
    g = make(n)                         # the same state, to recompute the rows
    g.set_wheels(rim)
    g._last_rim = last
    # What the robots really get: the slew clips the commands the filter let through.
    u = g.executed(pose, res.u)
    assert np.allclose(u[res.changed], res.u[res.changed], atol=1e-7)  # only what it reaches
    rims = g.rims(pose, u)
    assert (rims >= lo - TOL).all() and (rims <= hi + TOL).all()
    p = points(pose) + g.lead_s * g.point_velocity(pose, rim)
    allpairs = np.column_stack(np.triu_indices(n, 1))
    rows = g.rows(pose, p, allpairs)
    d, h = g.pair_terms(p, allpairs)
    assert np.array_equal(rows.d, d) and np.allclose(rows.h, h, rtol=0, atol=1e-15)
    b = rows.b
    row = -2 * np.einsum("ij,ij->i", d, u[allpairs[:, 0]] - u[allpairs[:, 1]])
    # Every row holds; or, where no command the slew reaches can meet them all, the QP
    # asked only that no barrier gets worse (bounds relaxed to include 0).
    assert (row <= np.maximum(b, 0.0) + 1e-5).all()
    w_lo, w_hi = g.wall_bounds(p)
    assert (u >= np.minimum(w_lo, 0.0) - 1e-5).all() and (u <= np.maximum(w_hi, 0.0) + 1e-5).all()
    assert np.array_equal(res.u[~res.changed], u_nom[~res.changed])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_lag_allowance_is_the_worst_a_lagging_wheel_can_do(seed: int):
    """Each wheel anywhere between its last two modelled rim speeds: the pair row rises by
    at most its lag allowance, which some corner of those boxes reaches, and which stays
    within the per-robot bound the frame radius uses."""
    rng = np.random.default_rng(seed)
    f = SafetyFilter(BODY, np.full(2, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                     G.max_wheel_speed_rad_s, workspace=None, margin=0.05, gamma=2.0,
                     lead_s=0.073, slew_per_frame=SLEW, period_s=1 / FPS)
    pose = np.c_[rng.uniform(-1, 1, (2, 2)), rng.uniform(-np.pi, np.pi, 2)]
    f.set_wheels(rng.uniform(-1, 1, (2, 2)) * f.speed[:, None])
    f._last_rim = f.rim
    f.set_wheels(rng.uniform(*f.reach()))
    before, now = f._last_rim.copy(), f.rim.copy()
    allow = f.allowance(pose)
    pairs = np.array([[0, 1]])
    point = points(pose)
    d, h = f.pair_terms(point, pairs)
    zero = np.zeros(2)
    worst = f.gamma * h[0] - f.rows(pose, point, pairs, allow._replace(turn=zero)).b[0]

    def row(rim):
        u = f.point_velocity(pose, rim)
        return -2.0 * d[0] @ (u[0] - u[1])

    corners = [row(np.where(pick, before, now)) - row(now)
               for pick in np.ndindex(2, 2, 2, 2) for pick in [np.reshape(pick, (2, 2)) == 1]]
    inside = [row(now + rng.uniform(0, 1, (2, 2)) * (before - now)) - row(now) for _ in range(50)]
    assert max(inside) <= worst + 1e-12
    assert np.isclose(max(corners), worst, rtol=1e-9, atol=1e-12)
    assert worst <= 2 * np.linalg.norm(d[0]) * allow.bound.sum() * (1 + 1e-9) + 1e-12
    # The turn adds 2‖d‖(t_i + t_j) on top.
    assert np.isclose(f.gamma * h[0] - f.rows(pose, point, pairs, allow).b[0] - worst,
                      2 * np.linalg.norm(d[0]) * allow.turn.sum())


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 8), st.integers(0, 2**31 - 1))
def test_each_rows_support_is_its_largest_over_the_reachable_commands(n: int, seed: int):
    """The support the QP keeps rows by is the largest the row gets at a corner of the rim
    boxes the slew reaches, and a row is flagged violated exactly where it is."""
    rng = np.random.default_rng(seed)
    f = make(n)
    pose = spread(rng, n)
    f.set_wheels(rng.uniform(-1, 1, (n, 2)) * f.speed[:, None])
    point, pairs = points(pose), np.column_stack(np.triu_indices(n, 1))
    u_exec = rng.normal(0, 0.3, (n, 2))
    rows = f.rows(pose, point, pairs, u_exec=u_exec)
    lo, hi = f.reach()
    best = np.full(len(pairs), -np.inf)
    for _ in range(64):
        u = f.point_velocity(pose, np.where(rng.integers(0, 2, (n, 2)) == 1, hi, lo))
        best = np.maximum(best, -2 * np.einsum("ij,ij->i", rows.d, u[pairs[:, 0]] - u[pairs[:, 1]]))
    assert (best <= rows.supp + 1e-12).all()
    for k, (i, j) in enumerate(pairs):      # every corner of the pair's two boxes
        corners = [f.point_velocity(pose[[i, j]], np.where(np.reshape(pick, (2, 2)) == 1,
                                                           hi[[i, j]], lo[[i, j]]), [i, j])
                   for pick in np.ndindex(2, 2, 2, 2)]
        top = max(-2 * rows.d[k] @ (c[0] - c[1]) for c in corners)
        assert np.isclose(top, rows.supp[k], rtol=1e-12, atol=1e-12)
    row = -2 * np.einsum("ij,ij->i", rows.d, u_exec[pairs[:, 0]] - u_exec[pairs[:, 1]])
    assert np.array_equal(rows.bad, row > rows.b)
