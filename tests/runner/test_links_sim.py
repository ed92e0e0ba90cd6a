"""Link faults in simulated runs (SIL firmware behind lossy simulated radios): robots on the
wrong ports, links that start under loss, consensus while a link is lost, and how fast a
lost link is noticed."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from mitotiani.links.errors import LinkError
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import parse_config
from mitotiani.runner.starts import random_starts
from mitotiani_sim.session import open_sim_session

from simcases import PAPER


def config_with(duration_s: float, *, ports=None, link=None, faults=(), seed: int = 3):
    """The paper's set-up, short, with the robots' ports and the simulated radio changed."""
    d = copy.deepcopy(PAPER)
    d.pop("variants")
    d["experiment"].update(duration_s=duration_s, seed=seed, name="test")
    d["simulation"]["pose_mode"] = "fast"
    d["simulation"]["faults"] = [dict(f) for f in faults]
    if link:
        d["simulation"]["link"] = dict(link)
    for robot, port in zip(d["robots"], ports or ()):
        robot["port"] = port
    cfg = parse_config(d, "test.toml")
    check_config(cfg, simulated=True)
    return cfg


def test_swapped_ports_refuse_the_run_before_motion_naming_both():
    cfg = config_with(6.0, ports=["sim://r2", "sim://r1", "sim://r3", "sim://r4"])
    with pytest.raises(LinkError) as info:
        open_sim_session(cfg, random_starts(cfg))
    text = str(info.value)
    assert "r1 at sim://r2" in text and "r2 at sim://r1" in text and "swapped" in text
    assert "r3" not in text and "r4" not in text


def test_two_robots_on_one_port_refuse_the_run_naming_both():
    cfg = config_with(6.0, ports=["sim://r1", "sim://r1", "sim://r3", "sim://r4"])
    with pytest.raises(LinkError, match=r"robots r1, r2 are given one port sim://r1"):
        open_sim_session(cfg, random_starts(cfg))
