"""The host's cost per camera frame in a simulated fast-pose run, step by step.

Runs the paper's 4 robots in fast pose mode (benchmarks/sim_realtime.py's case) and times
each step of the run loop (runner/experiment.py) on every frame:

  read      the session's frame source: advances the world one frame (the simulator)
  observe   the observer and the latency predictor
  news      the links' poll (telemetry decoding, link state machine) and the events
  control   reference, consensus and wheels (control/)
  send      the predictor's command record and the fleet's setpoints (sign, encode, write)
  record    the frame's log table (link columns included) written to the run log

Times are this thread's CPU time (a shared machine's waits for a core are not counted;
each timer costs a fraction of a µs). Baseline, measured in the same run: `read`, the
world's own per-frame cost; the host side (everything but read and control) is printed in
µs and as a ratio of it. The fastest of --repeat runs counts per step (other processes
only ever slow a step down).

    .venv/bin/python benchmarks/host_frame_cost.py [--seconds S] [--repeat N]
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import parse_config
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunLog
from mitotiani.runner.starts import random_starts
from mitotiani.simulator import load_simulator

from sim_realtime import paper

STEPS = ("read", "observe", "news", "control", "send", "record")
HOST = ("observe", "news", "send", "record")


def _timed(totals: dict, name: str, f):
    clock = time.thread_time     # CPU time: waits for a core on a shared machine not counted

    def wrapper(*args, **kwargs):
        t0 = clock()
        try:
            return f(*args, **kwargs)
        finally:
            totals[name] += clock() - t0
    return wrapper


def one_run(data: dict, out: Path) -> tuple[int, dict[str, float], float]:
    """(frames, CPU seconds per step summed over the run, CPU seconds of the run loop)."""
    cfg = parse_config(data, "benchmark")
    check_config(cfg)
    session = load_simulator().open_session(cfg, random_starts(cfg))
    totals = dict.fromkeys(STEPS, 0.0)
    try:
        with RunLog(out, cfg.name) as log:
            exp = Experiment(cfg, session.source, session.observe, session.links, log,
                             lockstep=True, time_origin=session.time_origin)
            exp.source = type("Timed", (), {"read": staticmethod(
                _timed(totals, "read", session.source.read))})()
            for step in STEPS[1:]:
                setattr(exp, f"_{step}", _timed(totals, step, getattr(exp, f"_{step}")))
            t0 = time.thread_time()
            result = exp.run()
            wall = time.thread_time() - t0
    finally:
        session.close()
    return result.frames, totals, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="runs; the fastest of each step counts")
    args = ap.parse_args()
    data = paper("fast", args.seconds)
    with tempfile.TemporaryDirectory() as tmp:
        runs = [one_run(data, Path(tmp)) for _ in range(args.repeat)]
    best = {s: min(t[s] / f for f, t, _ in runs) * 1e6 for s in STEPS}
    loop = min(w / f for f, _, w in runs) * 1e6
    host = sum(best[s] for s in HOST)
    print(f"load average {os.getloadavg()[0]:.2f}; {runs[0][0]} frames; "
          f"CPU µs per frame, fastest of {args.repeat}")
    for s in STEPS:
        print(f"  {s:8s} {best[s]:8.1f}{'   (host side)' if s in HOST else ''}")
    print(f"  {'loop':8s} {loop:8.1f}   (whole run loop, timers included)")
    print(f"host side {host:.1f} µs/frame = {host / best['read']:.2f}x the world's read "
          f"(baseline, {best['read']:.1f} µs)")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
