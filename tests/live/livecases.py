"""Short simulated runs watched by a live observer, and the checks of an operator's stop."""
from __future__ import annotations

import copy
from pathlib import Path
from collections.abc import Callable

import numpy as np

from mitotiani.live.observer import LiveObserver
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ExperimentConfig, parse_config, read_toml
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunData, RunLog, read_run
from mitotiani.runner.starts import random_starts
from mitotiani.runner.suite import run_meta
from mitotiani_sim.session import open_sim_session

# A stop reaches every robot's setpoints within this much run time of being asked for.
STOP_WITHIN_S = 0.1
# The firmware's measured wheel speeds count as stopped below this [rad/s].
STILL_RAD_S = 1e-3


def config(duration_s: float, *, variants: tuple[str, ...] = (), seed: int = 3) -> ExperimentConfig:
    """The paper's set-up in fast pose mode, `duration_s` long, converging for half of it;
    `variants`: those of the paper's runs, one after the other."""
    d = copy.deepcopy(read_toml(None)[0])
    d["variants"] = [v for v in d.get("variants", []) if v["name"] in variants]
    d["experiment"].update(duration_s=duration_s, seed=seed, seeds=1, name="live")
    d["stages"]["converge_s"] = duration_s / 2
    d["simulation"]["pose_mode"] = "fast"
    cfg = parse_config(d, "live.toml")
    check_config(cfg, simulated=True)
    return cfg


def run_watched(cfg, out: Path, live: LiveObserver,
                on_frame: Callable[[float], None] | None = None) -> RunData:
    """One simulated run through the real loop with `live` watching it."""
    starts = random_starts(cfg)
    session = open_sim_session(cfg, starts)
    hook = None if on_frame is None else (lambda t, *_: on_frame(t))
    try:
        with RunLog(out, cfg.name) as log:
            log.write_meta(run_meta(cfg, starts, session.mode))
            Experiment(cfg, session.source, session.observe, session.links, log,
                       on_frame=hook, after_stop=session.after_stop, lockstep=session.lockstep,
                       time_origin=session.time_origin, live=live).run()
    finally:
        session.close()
    return read_run(out, cfg.name)


def check_held(data: RunData, stop: dict, resume: dict | None) -> None:
    """Between a logged operator stop and its resume: every setpoint of the robots it named
    is zero from within STOP_WITHIN_S of the request, they are marked stopped, and their
    measured wheel speeds reach zero; after the resume they move again."""
    robots = [data.robots.index(name) for name in stop["robots"]]
    assert stop["t"] - stop["requested_t"] <= STOP_WITHIN_S
    # events carry their time rounded to the µs (runner/log.py): compare within half of it
    half_us = 0.5e-6
    t_end = resume["t"] - half_us if resume else np.inf
    held = (data.t >= stop["t"] - half_us) & (data.t < t_end)
    assert held.sum() >= 10, "hold too short to see the wheels stop"
    for column in ("wl_cmd", "wr_cmd"):
        assert (data.col(column)[held][:, robots] == 0).all(), column
    assert (data.col("stopped")[held][:, robots] == 1).all()
    # the firmware's own measurement (telemetry), before the resume
    speeds = np.abs(np.stack([data.col("speed_l"), data.col("speed_r")], -1))[held][:, robots]
    still = np.nan_to_num(speeds, nan=np.inf).max(axis=(1, 2)) < STILL_RAD_S
    assert still.any(), f"wheels still turning: {np.nanmin(speeds.max(axis=(1, 2))):.3g} rad/s"
    if resume is not None:
        after = data.t > resume["t"] + 0.1
        assert (np.abs(data.col("wl_cmd")[after][:, robots]) > 0).any()


def operator_events(data: RunData, kind: str) -> list[dict]:
    return [e for e in data.events if e["kind"] == kind]
