"""Formations sampled at many times at once (`references`, `Signal.sample`) agree with
one-time evaluation, for the library's signals, their combinations and user signals."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.control import formation as F
from mitotiani.control import signals as S
from mitotiani.control.errors import ConfigError

finite = st.floats(-2.0, 2.0)
rates = st.floats(-1.5, 1.5)


@st.composite
def formations(draw):
    n = draw(st.integers(2, 6))
    offsets = np.array(draw(st.lists(st.tuples(finite, finite), min_size=n, max_size=n)))
    centre = S.circle(draw(st.floats(0, 1)), draw(rates), phase=draw(finite))
    centre = centre + S.linear(np.array([draw(finite), draw(finite)]), draw(rates))
    scale = S.sinusoid(draw(st.floats(0, 0.3)), draw(rates), draw(finite), offset=1.0)
    if draw(st.booleans()):
        scale = scale * S.linear(1.0, draw(st.floats(0, 0.2)))
    orientation = S.linear(draw(finite), draw(rates))
    if draw(st.booleans()):
        orientation = orientation.after(S.linear(0.0, draw(st.floats(0.5, 2.0))))
    if draw(st.booleans()):
        # a user signal of scalar t only: no vectorised form, sampled one time at a time
        orientation = orientation + S.Signal(lambda t: 0.1 * np.sin(t), lambda t: 0.1 * np.cos(t))
    return F.Formation(offsets, centre=centre, orientation=orientation, scale=scale)


@settings(max_examples=60, deadline=None)
@given(formation=formations(), times=st.lists(st.floats(0, 100), min_size=1, max_size=12))
def test_references_at_many_times_equal_one_time_references(formation, times):
    xi, xi_dot = formation.references(np.array(times))
    for k, t in enumerate(times):
        one, one_dot = formation.reference(t)
        np.testing.assert_allclose(xi[k], one, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(xi_dot[k], one_dot, rtol=1e-12, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(d=st.integers(1, 3), n=st.integers(2, 5), times=st.lists(st.floats(0, 50), min_size=1,
                                                                   max_size=6))
def test_transform_and_plain_scale_formations_sample_like_one_time(d, n, times):
    rng = np.random.default_rng(d * 10 + n)
    offsets = rng.normal(size=(n, d))
    A = rng.normal(size=(d, d))
    forms = [F.Formation(offsets, centre=S.linear(np.ones(d), np.full(d, 0.3)), scale=S.linear(1.0, 0.1)),
             F.Formation(offsets, transform=S.sinusoid(A, 0.7, offset=np.eye(d)))]
    for form in forms:
        xi, xi_dot = form.references(times)
        assert xi.shape == (len(times), n, d)
        for k, t in enumerate(times):
            np.testing.assert_allclose(xi[k], form.reference(t)[0], atol=1e-12)
            np.testing.assert_allclose(xi_dot[k], form.reference(t)[1], atol=1e-12)


def loop_check(formation, min_distance, horizon_s, dt_s):
    """The check one sample time at a time: closest distance, or the first violation."""
    closest = np.inf
    for t in F.sample_times(horizon_s, dt_s):
        xi, _ = formation.reference(float(t))
        dist, i, j = F.closest_pair(xi)
        if dist < min_distance:
            return ("refused", i, j, round(float(t), 3))
        closest = min(closest, dist)
    return ("ok", closest)


@settings(max_examples=40, deadline=None)
@given(formation=formations(), min_distance=st.floats(0.0, 1.0))
def test_vectorised_spacing_check_agrees_with_a_loop_over_time(formation, min_distance):
    expect = loop_check(formation, min_distance, 20.0, 0.05)
    try:
        got = ("ok", F.check_spacing(formation, min_distance, horizon_s=20.0, dt_s=0.05))
    except ConfigError as exc:
        words = exc.reason.split()
        got = ("refused", int(words[1]), int(words[3]), float(exc.reason.split("t = ")[1].split(" s")[0]))
    if expect[0] == "ok":
        assert got[0] == "ok" and got[1] == pytest.approx(expect[1], rel=1e-12)
    else:
        # the same first time; the pair may differ only on an exact tie
        assert got[0] == "refused" and got[3] == expect[3]


def test_spacing_check_is_chunked_over_a_long_horizon(monkeypatch):
    monkeypatch.setattr(F, "_CHUNK_VALUES", 50)      # many small chunks
    formation = F.circle_formation(4, S.sinusoid(0.3, 0.01, np.pi / 2))
    with pytest.raises(ConfigError) as err:
        F.check_spacing(formation, 0.12, horizon_s=400.0, dt_s=0.05)
    t = float(err.value.reason.split("t = ")[1].split(" s")[0])
    assert t == pytest.approx(np.arccos(0.12 / (0.3 * np.sqrt(2))) / 0.01, abs=0.05)
