"""Random starts with the safety filter on (runner/starts.py): every barrier holds at the
first frame whatever the headings; off, the starts are the ones drawn before."""
from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.control.safety import SafetyFilter
from mitotiani.runner.config import ConfigError, parse_config
from mitotiani.runner.starts import random_starts

from simcases import PAPER


def cfg_for(seed: int, n: int = 4, safety: dict | None = None, **workspace):
    d = copy.deepcopy(PAPER)
    d.pop("variants")
    d["experiment"]["seed"] = seed
    base = d["robots"][0]
    d["robots"] = [{**base, "name": f"r{i + 1}", "port": f"sim://r{i + 1}", "marker_id": i + 1}
                   for i in range(n)]
    d["workspace"].update(workspace)
    if safety is not None:
        d["safety"] = safety
    return parse_config(d, "starts.toml")


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 16), st.floats(0.0, 0.15))
def test_every_barrier_holds_at_the_start(seed: int, n: int, margin: float):
    cfg = cfg_for(seed, n, {"enabled": True, "margin_m": margin})
    starts = random_starts(cfg)
    f = SafetyFilter.from_config(cfg)
    point = starts[:, :2] + f.ell[:, None] * np.column_stack([np.cos(starts[:, 2]),
                                                              np.sin(starts[:, 2])])
    pairs = np.column_stack(np.triu_indices(n, 1))
    _, h = f.pair_terms(point, pairs)
    lo, hi = f.wall_bounds(point)
    assert (h >= -1e-12).all()
    assert (lo <= 0).all() and (hi >= 0).all()          # every point inside its walls


@pytest.mark.parametrize("seed", [1, 7])
def test_off_the_starts_are_those_drawn_without_the_table(seed: int):
    absent = random_starts(cfg_for(seed))
    off = random_starts(cfg_for(seed, safety={"enabled": False, "margin_m": 0.3}))
    assert np.array_equal(absent, off)


def test_walls_that_leave_no_room_name_the_margin():
    cfg = cfg_for(1, 2, {"enabled": True, "margin_m": 0.6}, width_m=1.5, height_m=1.5)
    with pytest.raises(ConfigError, match="safety.margin_m"):
        random_starts(cfg)
