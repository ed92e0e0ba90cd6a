"""The sampled-data check: e[k+1] = e[k] − T μ e[k−d] per mode of αI + L."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.control.errors import ConfigError
from mitotiani.control.sampled import check_sampled, delay_frames, mode_radius


def simulate(t_mu: complex, d: int, steps: int = 4000) -> float:
    x = [1.0 + 0j] * (d + 1)                 # x[k], x[k-1], ..., x[k-d]
    for _ in range(steps):
        x = [x[0] - t_mu * x[d]] + x[:-1]
    return abs(x[0])


@pytest.mark.parametrize("d", [0, 1, 2, 3, 5])
def test_the_real_gain_limit_is_the_known_one(d):
    limit = 2 * math.sin(math.pi / (2 * (2 * d + 1)))
    assert mode_radius(np.array([0.99 * limit]), 1.0, d) < 1.0
    assert mode_radius(np.array([1.01 * limit]), 1.0, d) > 1.0


@settings(max_examples=60, deadline=None)
@given(re=st.floats(0.01, 1.5), im=st.floats(-0.5, 0.5), d=st.integers(0, 4))
def test_the_companion_radius_tells_whether_the_recursion_decays(re, im, d):
    radius = mode_radius(np.array([re + 1j * im]), 1.0, d)
    if abs(radius - 1.0) < 0.01:
        return                               # too close to tell in a few thousand steps
    assert (simulate(re + 1j * im, d) < 1e-3) == (radius < 1.0)


def test_the_delay_is_the_latency_in_whole_frames_plus_one():
    assert delay_frames(0.0, 1 / 30) == 1
    assert delay_frames(0.05, 1 / 30) == 3
    assert delay_frames(1 / 30, 1 / 30) == 2


def test_the_suggested_gain_is_stable_and_a_bit_more_is_not():
    lap = np.array([[1.0, -1.0], [-1.0, 1.0]])
    with pytest.raises(ConfigError) as info:
        check_sampled(lap, 100.0, 1 / 30, 0.05)
    best = float(info.value.reason.rsplit(" ", 1)[-1])
    check_sampled(lap, best, 1 / 30, 0.05)
    with pytest.raises(ConfigError):
        check_sampled(lap, best * 1.02, 1 / 30, 0.05)


def test_a_large_graph_is_checked_through_its_gershgorin_disc():
    n = 600
    lap = 2 * np.eye(n) - np.roll(np.eye(n), 1, axis=1) - np.roll(np.eye(n), -1, axis=1)
    check_sampled(lap, 0.25, 1 / 30, 0.05)
    with pytest.raises(ConfigError) as info:
        check_sampled(10 * lap, 0.25, 1 / 30, 0.05)
    assert info.value.key == "controller.topology"


def test_a_graph_too_heavy_even_for_a_tiny_alpha_says_both_must_shrink():
    lap = 200 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    with pytest.raises(ConfigError) as info:
        check_sampled(lap, 100.0, 1 / 30, 0.05)
    assert info.value.key == "controller.alpha" and "weights must shrink" in info.value.reason


def test_without_consensus_only_alpha_counts():
    check_sampled(None, 13.0, 1 / 30, 0.05)
    with pytest.raises(ConfigError) as info:
        check_sampled(None, 14.0, 1 / 30, 0.05)
    assert "13.3" in info.value.reason


@settings(max_examples=40, deadline=None)
@given(alpha=st.floats(1e3, 1.7e308), consensus=st.booleans())
def test_any_huge_gain_is_refused_naming_alpha_and_a_stable_value(alpha, consensus):
    """A gain past Tα = 2 can never be stable: refused by the alpha key with a suggestion
    that is itself stable, never an eigensolver's overflow."""
    lap = np.array([[1.0, -1.0], [-1.0, 1.0]]) if consensus else None
    with pytest.raises(ConfigError) as err:
        check_sampled(lap, alpha, 1 / 30, 0.05)
    assert err.value.key == "controller.alpha"
    best = float(str(err.value).rsplit(" ", 1)[1])
    assert 0 < best and check_sampled(lap, best, 1 / 30, 0.05).radius < 1.0
