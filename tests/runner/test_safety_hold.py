"""Robots the operator holds (live page STOP) are obstacles for the safety filter: the
others' barriers treat them as still discs, whatever their own command would be."""
from __future__ import annotations

import numpy as np
import pytest

from mitotiani.live.observer import LiveObserver
from mitotiani.robot import load_robot
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunLog, read_run
from mitotiani.runner.suite import run_meta
from mitotiani_sim.session import open_sim_session

from safetycases import centre_distances, offsets_config

BODY = load_robot().geometry.body_radius_m
# r2 is held where it starts, its goal ahead of it; r1's goal lies just past r2's start.
# Told to move on, r2 would seem to make room: only as a still disc does r1 stop short.
STARTS = [(-0.6, 0.0, 0.0), (0.0, 0.0, 0.0)]
GOALS = [(0.1, 0.0), (0.8, 0.0)]


def run_held(cfg, out):
    live = LiveObserver()
    live.hold.request(True, "r2", 0.0, "test")          # held from the first frame
    starts = np.asarray(STARTS, float)
    session = open_sim_session(cfg, starts)
    world, poses = session.sim, []
    try:
        with RunLog(out, cfg.name) as log:
            log.write_meta(run_meta(cfg, starts, session.mode))
            Experiment(cfg, session.source, session.observe, session.links, log,
                       on_frame=lambda *_: poses.append(world.poses().copy()),
                       after_stop=session.after_stop, lockstep=session.lockstep,
                       time_origin=session.time_origin, live=live).run()
    finally:
        session.close()
    return read_run(out, cfg.name), np.array(poses)


@pytest.mark.parametrize("safety", [True, False])
def test_a_held_robot_is_a_still_obstacle(tmp_path, safety):
    # Without consensus: r2's error would otherwise hold r1 back (the graph's business).
    cfg = offsets_config(GOALS, 4.0, safety={"enabled": safety}, controller={"consensus": False})
    data, poses = run_held(cfg, tmp_path)
    assert np.abs(data.col("wl_cmd")[:, 1]).max() == 0.0           # r2 never moved
    gap = centre_distances(poses).min() - 2 * BODY
    if safety:
        assert gap > 0
        assert any(e["kind"] == "safety_filter" for e in data.events)
    else:
        assert gap < 0                                              # r1 drives into it
