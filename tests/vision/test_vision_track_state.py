"""What a pose is worth: measured, coasting on a velocity estimate, coasting without one
(not valid), lost, never seen."""
import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani.vision import Tracker, TrackState

DT = 1 / 30
speeds = st.floats(-0.8, 0.8)


def truth(k, vx, vy):
    return np.array([[0.1 + vx * k * DT, -0.2 + vy * k * DT, 0.3]])


MISSING = np.full((1, 3), np.nan)


@settings(max_examples=40, deadline=None)
@given(vx=speeds, vy=speeds)
def test_a_refound_robot_coasting_without_a_velocity_is_not_valid(vx, vy):
    tr = Tracker(1)
    coast = tr.settings.max_coast_frames
    assert tr.state()[0] == TrackState.NEVER_SEEN and not tr.valid[0]
    states, errors = [], []

    def step(k, seen):
        tr.update(k * DT, truth(k, vx, vy) if seen else MISSING)
        states.append(TrackState(tr.state()[0]))
        if tr.valid[0]:
            errors.append(np.hypot(*(tr.poses()[0, :2] - truth(k, vx, vy)[0, :2])))

    for k in range(10):
        step(k, True)
    for k in range(10, 10 + coast + 3):
        step(k, False)
    assert states[9] == TrackState.MEASURED and states[10] == TrackState.COASTING
    assert states[-1] == TrackState.LOST and not tr.valid[0]
    k0 = 10 + coast + 3
    step(k0, True)                      # found again: one position, no velocity yet
    assert states[-1] == TrackState.MEASURED and tr.valid[0]
    for k in range(k0 + 1, k0 + 1 + coast):
        step(k, False)
        assert states[-1] == TrackState.NO_VELOCITY and not tr.valid[0] and tr.tracked[0]
    k1 = k0 + 1 + coast
    step(k1, True)                      # a second position: now it has a velocity
    for k in range(k1 + 1, k1 + 1 + coast):
        step(k, False)
        assert states[-1] == TrackState.COASTING and tr.valid[0]
    # Whenever a pose is reported valid it is near the truth.
    assert max(errors) < 0.002


def test_equal_timestamps_give_no_velocity():
    # A second position at the same instant says nothing about the velocity.
    tr = Tracker(1)
    tr.update(0.0, truth(0, 0.5, 0.0))
    tr.update(0.0, truth(0, 0.5, 0.0))
    tr.update(DT, MISSING)
    assert tr.state()[0] == TrackState.NO_VELOCITY


def test_localizer_reports_why_a_pose_is_not_valid(renderer, mapping, robot):
    from mitotiani.vision import Frame
    from vision_world import cover_marker_corner, make_localizer
    start = np.array([[-1.2, 0.6, 0.3], [1.1, 0.5, -1.0]])
    step = np.array([0.01, 0.0, 0.0])                  # 0.3 m/s
    loc = make_localizer(mapping, robot, range(2))
    coast = loc.settings.tracker.max_coast_frames
    found_at = 5 + coast + 3
    hidden = set(range(5, found_at)) | set(range(found_at + 1, found_at + 1 + coast))
    states = []
    for k in range(found_at + coast + 4):
        truth = start + k * step
        img = renderer.render(truth, range(2))
        if k in hidden:
            for c in range(4):
                cover_marker_corner(img, renderer, truth[0], corner=c, radius_px=14, grey=40)
        res = loc.update(Frame(k * DT, img))
        states.append(TrackState(res.state[0]))
        assert res.valid[1] and res.state[1] == TrackState.MEASURED
        assert (res.valid == (res.state <= TrackState.COASTING)).all()
        if res.valid[0]:
            assert np.hypot(*(res.poses[0, :2] - truth[0, :2])) < 0.003
    assert states[4] == TrackState.MEASURED and states[5] == TrackState.COASTING
    assert states[found_at - 1] == TrackState.LOST
    assert states[found_at] == TrackState.MEASURED
    assert set(states[found_at + 1:found_at + 1 + coast]) == {TrackState.NO_VELOCITY}
    assert states[-1] == TrackState.MEASURED
