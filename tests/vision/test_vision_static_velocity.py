"""A robot standing still: its velocity estimate is noise, and coasting on that noise
drifts. The filter must smooth it: its speed must stay well below what differencing two
frames gives (sqrt(2) sigma / dt per axis for a position noise sigma)."""
import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani.vision import Frame, Tracker

from vision_world import make_localizer

DT = 1 / 30
SMOOTHING = 0.75   # at most this fraction of the two-frame difference's noise


@settings(max_examples=20, deadline=None)
@given(sigma=st.floats(2e-5, 2e-3), seed=st.integers(0, 2 ** 32 - 1))
def test_a_still_robot_velocity_is_smoother_than_frame_differences(sigma, seed):
    rng = np.random.default_rng(seed)
    n, frames = 8, 400
    tr = Tracker(n)
    still = np.c_[rng.uniform(-1, 1, (n, 2)), rng.uniform(-3, 3, n)]
    rates = []
    for k in range(frames):
        z = still + rng.normal(0, 1, (n, 3)) * [sigma, sigma, 0.0]
        tr.update(k * DT, z)
        rates.append(tr.rate[:, :2].copy())
    rates = np.array(rates[50:])                        # after the start-up transient
    difference_noise = np.sqrt(2) * sigma / DT
    assert np.sqrt((rates ** 2).mean()) <= SMOOTHING * difference_noise
    # ... and so is the drift while coasting max_coast_frames on it.
    coast_s = tr.settings.max_coast_frames * DT
    assert np.abs(rates).max() * coast_s <= 4 * SMOOTHING * difference_noise * coast_s


def test_still_robots_on_rendered_frames_have_small_velocity(renderer, mapping, robot):
    # Headings on the pixel axes included: there edge tracking's result depends on where
    # its profiles start, and the poses swing 0.3 mm from frame to frame.
    poses = np.array([[0.765, -0.435, -3.132], [-1.2, 0.6, 0.0], [1.1, 0.5, np.pi / 2],
                      [-0.9, -0.6, 2.0], [1.3, -0.7, -2.6], [0.2, 0.3, 0.7]])
    loc = make_localizer(mapping, robot, range(len(poses)))
    raw, speed = [], []
    for k in range(60):
        res = loc.update(Frame(k * DT, renderer.render(poses, range(len(poses)))))
        assert res.measured.all()
        raw.append(res.raw[:, :2])
        speed.append(np.hypot(*loc.tracker.rate[:, :2].T))
    raw, speed = np.array(raw[15:]), np.array(speed[15:])
    # The bound comes from the localizer's own noise: differencing its poses.
    difference_speed = np.hypot(*(np.diff(raw, axis=0) / DT).transpose(2, 0, 1))
    rms = lambda a: np.sqrt((a ** 2).mean(axis=0))
    assert (rms(speed) <= SMOOTHING * rms(difference_speed)).all()
    # Coasting max_coast_frames on the worst of it drifts under 2 mm (it was ~4 mm).
    assert speed.max() * loc.settings.tracker.max_coast_frames * DT < 0.002
