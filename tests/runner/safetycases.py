"""Simulated runs for the safety filter and the collision counts: chosen starts and
offsets formations (robots driven at each other or at a wall)."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ExperimentConfig, parse_config
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunLog, read_run
from mitotiani.runner.suite import run_meta
from mitotiani_sim.session import open_sim_session

from simcases import PAPER, Recorded


def offsets_config(offsets, duration_s: float, *, safety: dict | None = None,
                   simulation: dict | None = None, controller: dict | None = None,
                   seed: int = 3, check: bool = True, **workspace) -> ExperimentConfig:
    """Robots held at fixed `offsets` from a still centre (the origin). check=False skips
    the checks before a run, e.g. to put a goal beyond a wall."""
    d = copy.deepcopy(PAPER)
    d.pop("variants")
    d["experiment"].update(duration_s=duration_s, seed=seed, name="safety")
    d["stages"]["converge_s"] = min(d["stages"]["converge_s"], duration_s / 2)
    d["formation"] = {"kind": "offsets", "offsets": [list(o) for o in offsets],
                      "radius_m": 1.0, "center_amplitude_m": 0.0, "rotation_rate_rad_s": 0.0}
    d["robots"] = d["robots"][:len(offsets)]
    d["simulation"].update(pose_mode="fast", **(simulation or {}))
    d["workspace"].update(workspace)
    d["controller"].update(controller or {})
    if safety is not None:
        d["safety"] = safety
    cfg = parse_config(d, "safety.toml")
    if check:
        check_config(cfg, simulated=True)
    return cfg


def run_from(cfg: ExperimentConfig, starts: np.ndarray, out: Path) -> Recorded:
    """Run `cfg` from `starts` (n, 3) through the real run loop, recording the true state."""
    starts = np.asarray(starts, float)
    session = open_sim_session(cfg, starts)
    world = session.sim
    t, wheels, poses = [], [], []

    def hook(*_):
        t.append(world.now())
        wheels.append(world.wheel_speeds().copy())
        poses.append(world.poses().copy())

    try:
        with RunLog(out, cfg.name) as log:
            log.write_meta(run_meta(cfg, starts, session.mode))
            result = Experiment(cfg, session.source, session.observe, session.links, log,
                                on_frame=hook, after_stop=session.after_stop,
                                lockstep=session.lockstep,
                                time_origin=session.time_origin,
                                world_events=session.events).run()
        final = world.wheel_speeds().copy()
    finally:
        session.close()
    return Recorded(result, read_run(out, cfg.name), np.array(t), np.array(wheels),
                    np.array(poses), final)


def centre_distances(poses: np.ndarray) -> np.ndarray:
    """(T, pairs) distances between the axle centres of every pair of robots."""
    i, j = np.triu_indices(poses.shape[1], 1)
    return np.hypot(*(poses[:, i, :2] - poses[:, j, :2]).transpose(2, 0, 1))
