"""Frame timestamps drive the filters: a non-finite one, or one before the previous frame's,
is refused naming the value; a repeated one is accepted (no time passed)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.vision import Frame, Tracker, VisionError

from vision_world import make_localizer

POSES = np.array([[-1.2, 0.6, 0.3], [1.1, 0.5, -1.0]])
non_finite = st.sampled_from([math.nan, math.inf, -math.inf])


@pytest.fixture(scope="module")
def image(renderer):
    return renderer.render(POSES, range(2))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "0.1", None])
def test_a_frame_with_a_bad_timestamp_is_refused_and_changes_nothing(mapping, robot, image, bad):
    loc = make_localizer(mapping, robot, range(2))
    first = loc.update(Frame(0.0, image))
    with pytest.raises(VisionError, match=f"timestamp.*{bad!r}"):
        loc.update(Frame(bad, image))
    assert loc.frames == 1
    again = loc.update(Frame(1 / 30, image))
    assert again.valid.all() and np.isfinite(again.poses).all()
    assert np.hypot(*(again.poses[:, :2] - first.poses[:, :2]).T).max() < 0.001


def test_a_frame_older_than_the_previous_one_is_refused(mapping, robot, image):
    loc = make_localizer(mapping, robot, range(2))
    loc.update(Frame(1.0, image))
    with pytest.raises(VisionError, match=r"0\.9 s is before the previous frame's 1\.0 s"):
        loc.update(Frame(0.9, image))
    assert loc.update(Frame(1.0, image)).measured.all()     # the same instant again: fine


@settings(max_examples=50, deadline=None)
@given(times=st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=8), bad=non_finite)
def test_tracker_takes_non_decreasing_finite_times_only(times, bad):
    tr = Tracker(1)
    z = np.array([[0.0, 0.0, 0.0]])
    last = -math.inf
    for t in times:
        if t < last:
            with pytest.raises(VisionError, match="before the previous frame"):
                tr.update(t, z)
        else:
            tr.update(t, z)
            last = t
    with pytest.raises(VisionError, match="not a finite number"):
        tr.update(bad, z)
    assert np.isfinite(tr.poses()).all() and tr.tracked.all()
