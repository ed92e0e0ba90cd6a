"""Short simulated runs of the paper's set-up for the runner tests."""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable

import numpy as np

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ExperimentConfig, parse_config, read_toml
from mitotiani.runner.experiment import Experiment, RunResult
from mitotiani.runner.log import RunLog, RunData, read_run
from mitotiani.runner.starts import random_starts
from mitotiani.runner.suite import run_meta
from mitotiani_sim.session import open_sim_session

PAPER, _, _ = read_toml(None)


# The first runs' protocol: one gain (α) and the moving formation from t = 0.
ONE_GAIN_STAGES = {"converge_mode": "track", "converge_alpha": 0.25}
# The short runs of these tests keep a 5 s stage 1 (paper.toml's is longer, for the farthest
# random starts: test_stages.py runs that one).
TEST_CONVERGE_S = 5.0


def config(duration_s: float, *, pose_mode: str = "fast", faults=(), topology="full",
           seed: int = 3, stages: dict | None = None, **experiment) -> ExperimentConfig:
    d = copy.deepcopy(PAPER)
    d.pop("variants")
    d["stages"].update({"converge_s": TEST_CONVERGE_S, **(stages or {})})
    d["experiment"].update(duration_s=duration_s, seed=seed, name="test", **experiment)
    d["controller"]["topology"] = topology
    d["simulation"]["pose_mode"] = pose_mode
    d["simulation"]["faults"] = [dict(f) for f in faults]
    cfg = parse_config(d, "test.toml")
    check_config(cfg, simulated=True)
    return cfg


@dataclass
class Recorded:
    result: RunResult | None
    data: RunData
    t: np.ndarray                          # world time at each frame
    wheels: np.ndarray                     # (T, n, 2) true wheel speeds
    poses: np.ndarray                      # (T, n, 3) true poses
    final_wheels: np.ndarray               # after the run's stop was delivered
    interrupted: bool = False
    extra: dict = field(default_factory=dict)


def run_recorded(cfg: ExperimentConfig, out: Path, *,
                 interrupt_at: float | None = None) -> Recorded:
    """Run one config through the real runner, recording the world's true state per frame."""
    starts = random_starts(cfg)
    session = open_sim_session(cfg, starts)
    world = session.sim
    t, wheels, poses = [], [], []

    def hook(t_run, observation, desired, measured):
        t.append(world.now())
        wheels.append(world.wheel_speeds().copy())
        poses.append(world.poses().copy())
        if interrupt_at is not None and t_run >= interrupt_at:
            raise KeyboardInterrupt

    result, interrupted = None, False
    try:
        with RunLog(out, cfg.name) as log:
            log.write_meta(run_meta(cfg, starts, session.mode))
            exp = Experiment(cfg, session.source, session.observe, session.links, log,
                             on_frame=hook, after_stop=session.after_stop,
                             lockstep=session.lockstep, time_origin=session.time_origin)
            try:
                result = exp.run()
            except KeyboardInterrupt:
                interrupted = True
        final = world.wheel_speeds().copy()
    finally:
        session.close()
    return Recorded(result, read_run(out, cfg.name), np.array(t), np.array(wheels),
                    np.array(poses), final, interrupted)


def events(data: RunData, kind: str, robot: str | None = None) -> list[dict]:
    return [e for e in data.events if e["kind"] == kind and (robot is None or e["robot"] == robot)]


def first_time(t: np.ndarray, mask: np.ndarray, after: float = -np.inf) -> float:
    idx = np.flatnonzero(mask & (t >= after))
    return float(t[idx[0]]) if len(idx) else float("inf")


Check = Callable[[Recorded], None]
