"""The tracker on synthetic measurements: properties over many motions."""
import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani.vision import Tracker, TrackerSettings
from mitotiani.vision.track import wrap

speeds = st.floats(-0.8, 0.8)
turn_rates = st.floats(-6.0, 6.0)


@settings(max_examples=40, deadline=None)
@given(vx=speeds, vy=speeds, w=turn_rates, th0=st.floats(-np.pi, np.pi), n=st.integers(1, 6))
def test_constant_velocity_motion_is_followed_across_the_angle_wrap(vx, vy, w, th0, n):
    tr = Tracker(n)
    dt = 1 / 30
    for k in range(60):
        t = k * dt
        truth = np.tile([0.1 + vx * t, -0.2 + vy * t, wrap(th0 + w * t)], (n, 1))
        accepted, rejected = tr.update(t, truth)
        assert accepted.all() and not rejected.any()
    est = tr.poses()
    assert np.abs(est[:, :2] - truth[:, :2]).max() < 1e-3
    assert np.abs(wrap(est[:, 2] - truth[:, 2])).max() < 1e-2
    assert np.all((est[:, 2] > -np.pi) & (est[:, 2] <= np.pi))
    # The rate estimate is the unwrapped one, not a jump of 2 pi at the wrap.
    np.testing.assert_allclose(tr.rate[:, 2], w, atol=0.05)


@settings(max_examples=30, deadline=None)
@given(jump=st.floats(0.2, 3.0), angle=st.floats(-np.pi, np.pi), coast=st.integers(0, 8))
def test_outliers_are_gated_and_missing_robots_coast_then_are_lost(jump, angle, coast):
    tr = Tracker(2, TrackerSettings(max_coast_frames=coast))
    still = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 1.0]])
    for k in range(10):
        tr.update(k / 30, still)
    bad = still.copy()
    bad[0, :2] += jump * np.array([np.cos(angle), np.sin(angle)])
    accepted, rejected = tr.update(10 / 30, bad)
    assert rejected.tolist() == [True, False] and accepted.tolist() == [False, True]
    np.testing.assert_allclose(tr.poses()[0], still[0], atol=1e-6)
    gone = still.copy()
    gone[0] = np.nan
    for k in range(coast + 2):
        tr.update((11 + k) / 30, gone)
        assert tr.tracked[0] == (k + 2 <= coast)  # the outlier frame was already a miss
        assert tr.tracked[1]
    # Once lost, a detection anywhere restarts the track there.
    far = still.copy()
    far[0, :2] = [-1.5, 0.9]
    accepted, _ = tr.update(1.0, far)
    assert accepted[0] and tr.tracked[0]
    np.testing.assert_allclose(tr.poses()[0, :2], far[0, :2])


def test_robots_never_seen_are_not_tracked_and_have_no_pose():
    tr = Tracker(3)
    meas = np.full((3, 3), np.nan)
    meas[1] = [0.5, 0.5, 0.0]
    tr.update(0.0, meas)
    assert tr.tracked.tolist() == [False, True, False]
    assert np.isnan(tr.poses()[[0, 2]]).all()
