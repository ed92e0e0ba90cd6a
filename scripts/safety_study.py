"""Collisions of 16 robots from random starts through the convergence stage, with the
safety filter on and off, over many seeds (docs/safety.md, "Measured").

Each seed runs twice from the same starts, the runner's random starts for the filter on
(where every barrier holds, runner/starts.py): [safety] enabled = true and false
(simulator contacts off, so bodies that meet pass through and every overlap is seen). A
collision is a pair whose true bodies (discs of body_radius_m about the axle centres, from
the world) begin to overlap; the closest approach is over the whole run. The runs are
spread over the executor's processes (--jobs).

    .venv/bin/python scripts/safety_study.py [--seeds 100] [--duration 8] [--jobs 2]

--paper: the paper's own job (its 4 robots, formation and 60 s, fast pose mode) with the
filter on and off from the same starts: the formation error over the tracking stage, the
frames the filter acted, collisions. Where the filter never acts the two runs agree.

    .venv/bin/python scripts/safety_study.py --paper [--seeds 10] [--jobs 2]
"""
from __future__ import annotations

import argparse
import copy
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from mitotiani.runner.checks import body_radius, check_config
from mitotiani.runner.config import parse_config, read_toml
from mitotiani.runner.executor import make_executor
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunLog
from mitotiani.runner.starts import random_starts
from mitotiani.runner.suite import run_meta
from mitotiani_sim.session import open_sim_session

N = 16


def config(seed: int, duration_s: float, safety: bool, **table):
    d, _, _ = read_toml(None)
    d = copy.deepcopy(d)
    d.pop("variants")
    d["experiment"].update(name=f"s{seed}_{'on' if safety else 'off'}", seed=seed,
                           duration_s=duration_s)
    d["stages"]["converge_s"] = min(5.0, duration_s / 2)
    # 16 on one circle need r >= 0.64 m to keep the filter's pair distance (0.27 m); turning
    # slower than the paper's 0.6 rad/s keeps the reference within 80 % of the top speed.
    d["formation"].update(radius_m=0.7, center_amplitude_m=0.3, rotation_rate_rad_s=0.4)
    # The full graph of 16 (degree 15) is unstable with 3 frames of delay (runner.checks).
    d["controller"]["topology"] = "ring"
    base = d["robots"][0]
    d["robots"] = [{**base, "name": f"r{i + 1}", "port": f"sim://r{i + 1}", "marker_id": i + 1}
                   for i in range(N)]
    d["simulation"]["pose_mode"] = "fast"
    d["safety"] = {"enabled": safety, **table}
    cfg = parse_config(d, "safety_study.toml")
    check_config(cfg, simulated=True)
    return cfg


def paper_config(seed: int, safety: bool):
    d, _, _ = read_toml(None)
    d = copy.deepcopy(d)
    d.pop("variants")
    d["experiment"].update(name=f"p{seed}_{'on' if safety else 'off'}", seed=seed)
    d["simulation"]["pose_mode"] = "fast"
    d["safety"] = {"enabled": safety}
    cfg = parse_config(d, "safety_paper.toml")
    check_config(cfg, simulated=True)
    return cfg


def paper_pair(seed: int) -> tuple[int, dict]:
    """The paper's job, filter on and off from the same starts: {on: (formation error over
    the tracking stage [m], frames the filter acted (converging, tracking), collisions)}."""
    from mitotiani.report.table import error_row
    from mitotiani.runner.log import read_run
    cfgs = {on: paper_config(seed, on) for on in (True, False)}
    starts = random_starts(cfgs[True])
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for on, cfg in cfgs.items():
            c, _, _ = run(cfg, Path(tmp), starts)
            data = read_run(Path(tmp), cfg.name)
            acted = [e["t"] for e in data.events if e["kind"] == "safety_filter"]
            late = sum(t >= cfg.converge_s for t in acted)
            out[on] = (error_row(data).formation, (len(acted) - late, late), c)
    return seed, out


def run(cfg, out: Path, starts: np.ndarray) -> tuple[int, float, int]:
    """(collisions, smallest true clearance [m], frames the filter acted)."""
    session = open_sim_session(cfg, starts)
    world, poses = session.sim, []
    try:
        with RunLog(out, cfg.name) as log:
            log.write_meta(run_meta(cfg, starts, session.mode))
            result = Experiment(cfg, session.source, session.observe, session.links, log,
                                on_frame=lambda *_: poses.append(world.poses()[:, :2].copy()),
                                after_stop=session.after_stop, lockstep=session.lockstep,
                                time_origin=session.time_origin,
                                world_events=session.events).run()
    finally:
        session.close()
    p = np.array(poses)
    i, j = np.triu_indices(cfg.n, 1)
    gap = np.hypot(*(p[:, i] - p[:, j]).transpose(2, 0, 1)) - 2 * body_radius(cfg)
    overlap = gap < 0
    onsets = overlap & ~np.vstack([np.zeros((1, len(i)), bool), overlap[:-1]])
    acted = sum(e["kind"] == "safety_filter" for e in result.events)
    return int(onsets.sum()), float(gap.min()), acted


def seed_pair(job: tuple[int, float, dict]) -> tuple[int, dict]:
    """One seed, filter on and off from the same starts: {on: (collisions, gap, acted)}."""
    seed, duration_s, table = job
    if duration_s is None:
        return paper_pair(seed)
    cfgs = {on: config(seed, duration_s, on, **table) for on in (True, False)}
    starts = random_starts(cfgs[True])
    with tempfile.TemporaryDirectory() as tmp:
        return seed, {on: run(cfg, Path(tmp), starts) for on, cfg in cfgs.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--duration", type=float, default=8.0)
    ap.add_argument("--jobs", type=int, default=None, help="processes (default: every core)")
    ap.add_argument("--margin", type=float, help="[safety] margin_m (default: its default)")
    ap.add_argument("--gamma", type=float, help="[safety] gamma_per_s")
    ap.add_argument("--no-lag", action="store_true",
                    help="[safety] lag = false: no wheel model, barriers on the points as seen")
    ap.add_argument("--paper", action="store_true", help="the paper's job, on and off")
    args = ap.parse_args()
    if args.paper:
        return paper_main(range(args.first_seed, args.first_seed + args.seeds), args.jobs)
    table = {k: v for k, v in (("margin_m", args.margin), ("gamma_per_s", args.gamma),
                               ("lag", False if args.no_lag else None)) if v is not None}
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    totals = {True: [], False: []}
    t0 = time.perf_counter()
    print(f"load: {os.getloadavg()[0]:.2f} (1 min); [safety] {table or 'defaults'}", flush=True)
    with make_executor(jobs=args.jobs, runs=len(seeds)) as ex:
        for outcome in ex.outcomes(seed_pair, [(k, args.duration, table) for k in seeds]):
            if outcome.error is not None:
                raise outcome.error
            seed, res = outcome.value
            line = [f"seed {seed:3d}:"]
            for on in (True, False):
                c, gap, acted = res[on]
                totals[on].append((c, gap))
                line.append(f"{'on ' if on else 'off'} {c:3d} collisions, min clearance "
                            f"{gap * 1000:7.1f} mm" + (f", filter acted {acted} frames" if on else ""))
            print("  ".join(line), flush=True)
    for on in (True, False):
        c = [x[0] for x in totals[on]]
        print(f"filter {'on ' if on else 'off'}: {sum(c)} collisions over {len(c)} seeds "
              f"({sum(x > 0 for x in c)} seeds with any); min clearance "
              f"{min(x[1] for x in totals[on]) * 1000:.1f} mm")
    print(f"{time.perf_counter() - t0:.0f} s; load {os.getloadavg()[0]:.2f} (1 min)")


def paper_main(seeds, jobs) -> None:
    print(f"load: {os.getloadavg()[0]:.2f} (1 min); the paper's job, [safety] defaults")
    print("| seed | error on [mm] | error off [mm] | difference [mm] | filter acted [frames] "
          "converging / tracking | collisions on | collisions off |\n"
          "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    rows = []
    with make_executor(jobs=jobs, runs=len(seeds)) as ex:
        for outcome in ex.outcomes(seed_pair, [(k, None, {}) for k in seeds]):
            if outcome.error is not None:
                raise outcome.error
            seed, r = outcome.value
            rows.append((seed, r))
            (e1, acted, c1), (e0, _, c0) = r[True], r[False]
            print(f"| {seed} | {e1 * 1e3:.2f} | {e0 * 1e3:.2f} | {(e1 - e0) * 1e3:+.3f} | "
                  f"{acted[0]} / {acted[1]} | {c1} | {c0} |", flush=True)
    print(f"load: {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
