"""The compiled forward prediction (runner/latency_kernel.py) gives, bit for bit, what the
numpy expression it replaced gives: the same poses for any commands, capture and control
times, NaN poses included, and the same wrapped angles as vision.track.wrap."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays
from bitwise import bits

from mitotiani.runner.latency import ForwardPredictor
from mitotiani.runner.latency_kernel import wrap_angle
from mitotiani.vision.track import wrap


def reference(sent, stamp, pose, now):
    """The numpy predictor as it was: sent = [(time in effect, v (n,), omega (n,))]."""
    zero = np.zeros(len(pose))

    def in_effect(t):
        for t_eff, v_k, w_k in reversed(sent):
            if t_eff <= t:
                return v_k, w_k
        return zero, zero

    if not now > stamp:
        return pose
    cuts = []
    for t, _, _ in reversed(sent):
        if t <= stamp:
            break
        if t < now:
            cuts.append(t)
    cuts.reverse()
    x, y, th = pose[:, 0].copy(), pose[:, 1].copy(), pose[:, 2].copy()
    for a, b in zip([stamp, *cuts], [*cuts, now]):
        v, w = in_effect(a)
        dt = b - a
        mid = th + 0.5 * w * dt
        x += v * dt * np.cos(mid)
        y += v * dt * np.sin(mid)
        th = th + w * dt
    out = np.empty_like(pose)
    out[:, 0], out[:, 1], out[:, 2] = x, y, wrap(th)
    return out


speeds = st.floats(-3.0, 3.0, allow_nan=False)
angles = st.one_of(st.floats(-50.0, 50.0), st.sampled_from(
    [math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 1e-300, -1e-300, 2 * math.pi,
     -2 * math.pi, math.nextafter(math.pi, 0), math.nextafter(-math.pi, 0)]))


@st.composite
def histories(draw):
    n = draw(st.integers(1, 6))
    k = draw(st.integers(0, 120))           # commands: past the arrays' first 64 rows too
    gaps = draw(st.lists(st.floats(0.0, 0.05), min_size=k, max_size=k))
    delay = draw(st.sampled_from([0.0, 0.01, 0.04]))
    times = np.cumsum(gaps).tolist()
    commands = [(t, np.array(draw(st.lists(speeds, min_size=n, max_size=n))),
                 np.array(draw(st.lists(speeds, min_size=n, max_size=n)))) for t in times]
    pose = draw(arrays(float, (n, 3), elements=st.one_of(st.floats(-2.0, 2.0), angles,
                                                         st.just(math.nan))))
    end = times[-1] if times else 0.0
    now = end + draw(st.floats(-0.2, 0.1))
    stamp = now - draw(st.floats(-0.01, 0.3))
    return n, delay, commands, pose, stamp, now


@settings(max_examples=300, deadline=None)
@given(histories(), st.sampled_from([0.3, 2.0]))
def test_the_compiled_prediction_is_the_numpy_one_bit_for_bit(case, history_s):
    n, delay, commands, pose, stamp, now = case
    predictor = ForwardPredictor(n, command_delay_s=delay, history_s=history_s)
    kept = []
    for t, v, w in commands:
        predictor.commanded(t, v, w)
        kept.append((t + delay, v, w))
        while len(kept) > 1 and kept[1][0] < t - history_s:
            kept.pop(0)
    got = predictor(stamp, pose, np.ones(n, bool), now)
    assert bits(got) == bits(reference(kept, stamp, pose, now))


@settings(max_examples=500, deadline=None)
@given(st.one_of(angles, st.floats(allow_nan=True, allow_infinity=True)))
def test_wrap_angle_is_track_wrap(a):
    with np.errstate(invalid="ignore"):      # inf: NaN, as numpy's remainder gives
        expected = wrap(np.array([a]))[0]
    assert bits(wrap_angle(a)) == bits(expected)


def test_poses_of_another_fleet_size_are_refused():
    predictor = ForwardPredictor(3)
    predictor.commanded(0.0, np.ones(3), np.ones(3))
    try:
        predictor(0.0, np.zeros((4, 3)), np.ones(4, bool), 0.05)
    except ValueError as exc:
        assert "(3, 3)" in str(exc) and "(4, 3)" in str(exc)
    else:
        raise AssertionError("a (4, 3) pose array was taken by a 3-robot predictor")
