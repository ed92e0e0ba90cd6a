"""Collisions of 16 robots from random starts through the convergence stage, with the
safety filter on and off, over many seeds (docs/control.md, "Safety filter").

Each seed runs twice with the same starts (the runner's random starts, or with
--safe-starts starts where every pair barrier already holds): [safety] enabled = true and false (simulator
contacts off, so bodies that meet pass through and every overlap is seen). A collision is
a pair whose true bodies (discs of body_radius_m about the axle centres, from the world)
begin to overlap; the closest approach is over the whole run.

    .venv/bin/python scripts/safety_study.py [--seeds 20] [--duration 8]
"""
from __future__ import annotations

import argparse
import copy
import tempfile
import time
from pathlib import Path

import numpy as np

from mitotiani.runner.checks import body_radius, check_config
from mitotiani.runner.config import parse_config, read_toml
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


def safe_starts(cfg) -> np.ndarray:
    """Random starts (seeded like random_starts) where every pair barrier already holds:
    axle centres at least the filter's pair distance + 2ℓ apart, whatever the headings."""
    from mitotiani.control.safety import SafetyFilter
    f = SafetyFilter.from_config(cfg)
    spacing = 2 * f.rho.max() + f.margin + 2 * np.abs(f.ell).max()
    rng = np.random.default_rng(cfg.seed)
    hx, hy = np.array(cfg.workspace_m) / 2 - cfg.start_margin_m - f.rho.max()
    placed: list[np.ndarray] = []
    while len(placed) < N:
        p = rng.uniform((-hx, -hy), (hx, hy))
        if not placed or np.hypot(*(np.asarray(placed) - p).T).min() >= spacing:
            placed.append(p)
    return np.column_stack([placed, rng.uniform(-np.pi, np.pi, N)])


def run(cfg, out: Path, safe: bool) -> tuple[int, float, int]:
    """(collisions, smallest true clearance [m], frames the filter acted)."""
    starts = safe_starts(cfg) if safe else random_starts(cfg)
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
    i, j = np.triu_indices(N, 1)
    gap = np.hypot(*(p[:, i] - p[:, j]).transpose(2, 0, 1)) - 2 * body_radius(cfg)
    overlap = gap < 0
    onsets = overlap & ~np.vstack([np.zeros((1, len(i)), bool), overlap[:-1]])
    acted = sum(e["kind"] == "safety_filter" for e in result.events)
    return int(onsets.sum()), float(gap.min()), acted


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--duration", type=float, default=8.0)
    ap.add_argument("--margin", type=float, help="[safety] margin_m (default: its default)")
    ap.add_argument("--gamma", type=float, help="[safety] gamma_per_s")
    ap.add_argument("--safe-starts", action="store_true",
                    help="draw starts where every pair barrier holds (h >= 0) instead of "
                         "the runner's random starts (0.144 m apart)")
    args = ap.parse_args()
    table = {k: v for k, v in (("margin_m", args.margin), ("gamma_per_s", args.gamma))
             if v is not None}
    totals = {True: [], False: []}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(1, args.seeds + 1):
            t0 = time.perf_counter()
            line = [f"seed {seed:3d}:"]
            for on in (True, False):
                c, gap, acted = run(config(seed, args.duration, on, **table), Path(tmp),
                                    args.safe_starts)
                totals[on].append((c, gap))
                line.append(f"{'on ' if on else 'off'} {c:3d} collisions, min clearance "
                            f"{gap * 1000:7.1f} mm" + (f", filter acted {acted} frames" if on else ""))
            print("  ".join(line) + f"  ({time.perf_counter() - t0:.0f} s)", flush=True)
    for on in (True, False):
        c = [x[0] for x in totals[on]]
        print(f"filter {'on ' if on else 'off'}: {sum(c)} collisions over {len(c)} seeds "
              f"({sum(x > 0 for x in c)} seeds with any); min clearance "
              f"{min(x[1] for x in totals[on]) * 1000:.1f} mm")


if __name__ == "__main__":
    main()
