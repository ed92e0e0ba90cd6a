"""Robots out of the consensus term and back in: consensus_control's `shown` weights and
the Membership that sets them."""
from __future__ import annotations

import numpy as np

from mitotiani.control import consensus_control
from mitotiani.control.membership import NEAR_M, RAMP_S, Membership


def test_shown_weights_hide_an_error_from_the_neighbours_only():
    lap = np.array([[2.0, -1, -1], [-1, 2, -1], [-1, -1, 2]])   # three robots, all connected
    rng = np.random.default_rng(1)
    xi, xi_d, v = rng.normal(size=(3, 2)), rng.normal(size=(3, 2)), rng.normal(size=(3, 2))
    paper = consensus_control(xi, xi_d, v, 0.3, lap)
    np.testing.assert_allclose(consensus_control(xi, xi_d, v, 0.3, lap, np.ones(3)), paper)
    hidden = consensus_control(xi, xi_d, v, 0.3, lap, np.array([1.0, 0.0, 1.0]))
    # as if robot 1 had no error, for robots 0 and 2 ...
    zeroed = xi.copy()
    zeroed[1] = xi_d[1]
    np.testing.assert_allclose(hidden[[0, 2]], consensus_control(zeroed, xi_d, v, 0.3, lap)[[0, 2]])
    # ... while robot 1 still sees theirs
    np.testing.assert_allclose(hidden[1], paper[1])


def test_a_robot_back_waits_until_near_then_ramps_in_without_a_step():
    m = Membership(3)
    err = np.array([0.005, 0.8, 0.005])
    assert m.shown(0.0, np.ones(3, bool), err) is None          # all in: the paper's law
    w = m.shown(0.1, np.array([True, False, True]), err)
    assert w.tolist() == [1.0, 0.0, 1.0]
    # back, but far from the formation: still hidden
    w = m.shown(0.2, np.ones(3, bool), err)
    assert w[1] == 0.0
    # near: rises by one frame's share at a time, never jumps
    t, prev, steps = 0.2, 0.0, []
    while w is not None:
        t += 1 / 30
        w = m.shown(t, np.ones(3, bool), np.array([0.005, NEAR_M / 2, 0.005]))
        now = 1.0 if w is None else w[1]
        steps.append(now - prev)
        prev = now
    assert max(steps) <= 1 / 30 / RAMP_S + 1e-9
    assert m.all_in
