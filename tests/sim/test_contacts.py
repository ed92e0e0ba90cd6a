"""The contact model (contacts.py) alone and in a world: no interpenetration, walls hold,
friction, events, and nothing changes where nothing touches."""
from __future__ import annotations

import numpy as np

from mitotiani_sim.contacts import Contacts

R = 0.06


def straight_path(start: np.ndarray, velocity: np.ndarray, k: int = 10, dt: float = 0.01):
    """Sub-step path (k+1, n, 3) of robots moving at constant velocity for one period."""
    f = np.linspace(0.0, 1.0, k + 1)[:, None, None]
    path = np.repeat(start[None], k + 1, axis=0).astype(float)
    path[:, :, :2] += f * velocity[None] * dt
    return path


def run(contacts: Contacts, pose: np.ndarray, velocity: np.ndarray, periods: int):
    """Drive robots at constant velocities; returns the poses after every period."""
    out = []
    for p in range(periods):
        path = straight_path(pose, velocity)
        pose = path[-1].copy()
        contacts.resolve(path, pose, p * 0.01)
        assert np.array_equal(path[-1, :, :2], pose[:, :2])
        out.append(pose.copy())
    return np.array(out)


def test_nothing_near_nothing_changes():
    c = Contacts(R, walls=(4.0, 2.0))
    start = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    path = straight_path(start, np.array([[0.2, 0.0], [-0.2, 0.0]]))
    before = path.copy()
    c.resolve(path, path[-1].copy(), 0.0)
    assert np.array_equal(path, before) and c.drain() == []


def test_head_on_bodies_never_overlap_and_a_contact_is_logged():
    c = Contacts(R)
    pose = np.array([[-0.3, 0.0, 0.0], [0.3, 0.001, np.pi]])
    poses = run(c, pose, np.array([[0.3, 0.0], [-0.3, 0.0]]), 200)
    gap = np.hypot(*(poses[:, 0, :2] - poses[:, 1, :2]).T)
    assert gap.min() >= 2 * R - 1e-9
    events = c.drain()
    assert len(events) == 1 and events[0]["kind"] == "contact" and events[0]["other"] == 1


def test_a_robot_pushed_against_a_wall_stays_inside():
    c = Contacts(R, walls=(2.0, 1.0), robots=False)
    poses = run(c, np.array([[0.7, 0.3, 0.0]]), np.array([[0.4, 0.2]]), 300)
    assert (np.abs(poses[:, 0, 0]) + R <= 1.0 + 1e-12).all()
    assert (np.abs(poses[:, 0, 1]) + R <= 0.5 + 1e-12).all()
    assert {e["wall"] for e in c.drain()} == {"x+", "y+"}


def test_friction_slows_sliding_along_another_body():
    # Robot 0 presses on a still robot 1 while sliding past it: friction drags it back.
    free, rough = (Contacts(R, friction=mu) for mu in (0.0, 1.0))
    pose = np.array([[0.0, 0.0, 0.0], [0.0, 2 * R, 0.0]])
    v = np.array([[0.2, 0.1], [0.0, 0.0]])
    slid = [run(c, pose, v, 20)[-1, 0, 0] for c in (free, rough)]
    assert slid[1] < slid[0]


def test_a_crowd_settles_without_overlap():
    rng = np.random.default_rng(1)
    n = 200
    pose = np.c_[rng.uniform(-1, 1, (n, 2)), np.zeros(n)]
    c = Contacts(R, walls=(2.4, 2.4))
    poses = run(c, pose, -pose[:, :2] * 0.5, 200)       # everyone pushes to the centre
    from scipy.spatial.distance import pdist
    assert pdist(poses[-1, :, :2]).min() >= 2 * R * (1 - 0.05)
