"""Real-time factor of simulated experiment runs (simulated seconds per wall second).

Cases (targets from the simulator issue):
  paper, rendered  4 robots, 1280x720 frames rendered and the host's ArUco localizer (>= 10x)
  paper, fast      4 robots, noisy true poses                                       (>= 100x)
  100 robots, fast ring of 100 on a larger floor                                    (>= 1x)

Baselines, measured in the same run: the wall clock itself (1x = real time) and the world
alone (the same robots and simulated time with the firmware, plant and links, but no host:
no localization, control, protocol or logging), so the host's share is visible.

The targets hold with a core free. On a shared machine wall time also counts the waits for
a core, so the CPU time of this process is printed too (simulated seconds per CPU second):
it is what the run costs, and what another process's load disturbs least.

    .venv/bin/python benchmarks/sim_realtime.py [--seconds S] [--repeat N]
"""
from __future__ import annotations

import argparse
import copy
import tempfile
import time
from pathlib import Path

import numpy as np

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import parse_config, read_toml
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunLog
from mitotiani.runner.starts import random_starts
from mitotiani_sim.session import open_sim_session


def paper(pose_mode: str, seconds: float) -> dict:
    d, _, _ = read_toml(None)
    d = copy.deepcopy(d)
    d.pop("variants")
    d["experiment"].update(duration_s=seconds, name=f"paper_{pose_mode}")
    d["simulation"]["pose_mode"] = pose_mode
    # A short case keeps both stages: the run must outlast stage 1 (10 s in paper.toml).
    d["stages"]["converge_s"] = min(d["stages"]["converge_s"], seconds / 2)
    return d


def hundred(seconds: float) -> dict:
    d = paper("fast", seconds)
    n = 100
    d["experiment"]["name"] = "ring100_fast"
    d["workspace"].update(width_m=8.0, height_m=8.0)
    d["camera"]["dictionary"] = "DICT_4X4_250"
    d["controller"]["topology"] = "ring"
    d["formation"]["radius_m"] = 2.5          # 100 robots 0.157 m apart on the circle
    # turning at the paper's 0.6 rad/s a 2.5 m circle asks 1.6 m/s of 0.54 m/s robots
    # (refused before motion); 0.1 rad/s keeps the reference at 0.39 m/s
    d["formation"]["rotation_rate_rad_s"] = 0.1
    d["robots"] = [{"name": f"r{i + 1}", "marker_id": i + 1} for i in range(n)]
    return d


def run_host(data: dict, out: Path) -> tuple[float, float, float, float]:
    """(simulated s, wall s of the run loop, CPU s of it, wall s to connect) of one run
    through the runner."""
    cfg = parse_config(data, "benchmark")
    check_config(cfg)
    t0 = time.perf_counter()
    session = open_sim_session(cfg, random_starts(cfg))
    t1 = time.perf_counter()
    try:
        with RunLog(out, cfg.name) as log:
            exp = Experiment(cfg, session.source, session.observe, session.links, log,
                             lockstep=True, time_origin=session.time_origin)
            t_run, c_run = time.perf_counter(), time.process_time()
            result = exp.run()
        wall = time.perf_counter() - t_run      # until the log is complete on disk
        cpu = time.process_time() - c_run
    finally:
        session.close()
    return result.t_end, wall, cpu, t1 - t0


def run_world_alone(data: dict) -> tuple[float, float, float]:
    """The same world advanced frame by frame with nobody driving it."""
    from mitotiani_sim.world import World
    cfg = parse_config(data, "benchmark")
    with World(random_starts(cfg), robot=cfg.robots[0].description,
               names=[r.name for r in cfg.robots], seed=cfg.seed) as world:
        period = 1.0 / cfg.camera.fps
        frames = int(round(cfg.duration_s / period))
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(frames):
            world.advance(period)
            world.poses()
        return frames * period, time.perf_counter() - t0, time.process_time() - c0


def record_traffic(data: dict) -> list[tuple]:
    """One real run through the runner, its simulator-facing calls in order: every frame
    read, every other world advance, every sim:// port call with what it returned."""
    from mitotiani_sim.session import _SimSource
    from mitotiani_sim.urlhandler import protocol_sim
    from mitotiani_sim.world import World
    events: list[tuple] = []
    inside = [False]
    orig = (_SimSource.read, World.advance, protocol_sim.Serial.read, protocol_sim.Serial.write,
            protocol_sim.Serial.in_waiting, protocol_sim.Serial.reset_input_buffer)

    def frame(self):
        events.append(("frame",))
        inside[0] = True
        try:
            return orig[0](self)
        finally:
            inside[0] = False

    def advance(self, dt):
        if not inside[0]:
            events.append(("advance", dt))
        return orig[1](self, dt)

    def read(self, size=1):
        got = orig[2](self, size)
        events.append(("read", self._port, size, got))
        return got

    def write(self, b):
        events.append(("write", self._port, bytes(b)))
        return orig[3](self, b)

    def waiting(self):
        events.append(("wait", self._port))
        return orig[4].fget(self)

    def reset_input(self):
        events.append(("reset", self._port))
        return orig[5](self)

    _SimSource.read, World.advance = frame, advance
    protocol_sim.Serial.read, protocol_sim.Serial.write = read, write
    protocol_sim.Serial.in_waiting, protocol_sim.Serial.reset_input_buffer = property(waiting), reset_input
    try:
        with tempfile.TemporaryDirectory() as tmp:
            run_host(data, Path(tmp))
    finally:
        (_SimSource.read, World.advance, protocol_sim.Serial.read, protocol_sim.Serial.write,
         protocol_sim.Serial.in_waiting, protocol_sim.Serial.reset_input_buffer) = orig
    return events


def replay_traffic(data: dict, events: list[tuple]) -> tuple[dict, int, float, bool]:
    """The simulator's own cost in a real run: its recorded calls replayed without the host
    (same seed, so the same bytes come back). ({part: seconds}, frames, simulated s,
    identical?); the
    parts: the world advancing (its plant step apart), the fast camera, the ports."""
    import serial
    from mitotiani_sim.session import open_sim_parts
    cfg = parse_config(data, "benchmark")
    parts = open_sim_parts(cfg, random_starts(cfg))
    world, source, clock = parts.world, parts.source, time.perf_counter
    spent = dict.fromkeys(("world: firmware + links", "world: plant step", "camera (fast poses)",
                           "sim:// ports"), 0.0)
    inner_advance, inner_step = world.advance_until, world._step_plant

    def advance_until(t_us):
        t0 = clock()
        inner_advance(t_us)
        spent["world: firmware + links"] += clock() - t0

    def step():
        t0 = clock()
        inner_step()
        spent["world: plant step"] += clock() - t0

    world.advance_until, world._step_plant = advance_until, step
    ports = {}
    same, frames = True, 0
    try:
        for e in events:
            kind = e[0]
            if kind == "frame":
                frames += 1
                before = spent["world: firmware + links"]
                t0 = clock()
                source.read()
                spent["camera (fast poses)"] += clock() - t0 - (spent["world: firmware + links"] - before)
            elif kind == "advance":
                world.advance(e[1])
            else:
                port = ports.get(e[1])
                if port is None:
                    port = ports[e[1]] = serial.serial_for_url(e[1], timeout=0)
                t0 = clock()
                if kind == "read":
                    same &= port.read(e[2]) == e[3]
                elif kind == "write":
                    port.write(e[2])
                elif kind == "wait":
                    same &= port.in_waiting >= 0
                else:
                    port.reset_input_buffer()
                spent["sim:// ports"] += clock() - t0
        sim_s = world.now()
    finally:
        for port in ports.values():
            port.close()
        world.close()
    spent["world: firmware + links"] -= spent["world: plant step"]
    return spent, frames, sim_s, same


def print_breakdown(data: dict, repeat: int) -> None:
    """Per camera frame, where the simulator's time goes in a real run (each part's best
    of `repeat` replays: other processes only ever slow a part down)."""
    events = record_traffic(data)
    runs = [replay_traffic(data, events) for _ in range(repeat)]
    _, frames, sim_s, _ = runs[0]
    best = {part: min(r[0][part] for r in runs) for part in runs[0][0]}
    total = sum(best.values())
    print(f"\nsimulator's own time per camera frame in a real paper fast run "
          f"(its calls recorded, then replayed without the host; each part's best of {repeat}; "
          f"replies {'identical' if all(r[3] for r in runs) else 'DIFFERENT'}):")
    for part, sec in best.items():
        print(f"  {part:28s} {sec / frames * 1e6:7.1f} us")
    print(f"  {'total':28s} {total / frames * 1e6:7.1f} us "
          f"({frames} frames, {sim_s:.1f} s simulated: {sim_s / total:.0f}x real time)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per case")
    ap.add_argument("--repeat", type=int, default=3, help="runs per case; the fastest counts "
                    "(other processes on the machine only ever slow a run down)")
    args = ap.parse_args()
    s = args.seconds
    cases = [("paper, rendered + detector", paper("rendered", s), 10.0),
             ("paper, fast poses", paper("fast", s), 100.0),
             ("100 robots, fast poses", hundred(max(s / 2, 6.0)), 1.0)]
    print("real-time factor = simulated seconds / wall seconds (baseline: wall clock = 1x)")
    print(f"{'case':30s} {'sim s':>6s} {'wall s':>7s} {'RTF':>8s} {'target':>7s} "
          f"{'world alone RTF':>16s} {'host share':>10s} {'connect s':>9s} "
          f"{'CPU RTF':>8s} {'world CPU RTF':>13s}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, data, target in cases:
            runs = [run_host(data, Path(tmp)) for _ in range(args.repeat)]
            sim_s, wall, _, connect = min(runs, key=lambda r: r[1] / r[0])
            cpu_rtf = max(r[0] / r[2] for r in runs)
            worlds = [run_world_alone(data) for _ in range(args.repeat)]
            w_sim, w_wall, _ = min(worlds, key=lambda r: r[1] / r[0])
            w_cpu_rtf = max(r[0] / r[2] for r in worlds)
            rtf, w_rtf = sim_s / wall, w_sim / w_wall
            share = 1.0 - (w_wall / w_sim) / (wall / sim_s)
            verdict = "ok" if rtf >= target else "MISSED"
            print(f"{name:30s} {sim_s:6.1f} {wall:7.2f} {rtf:7.1f}x {target:6.0f}x "
                  f"{w_rtf:15.1f}x {share * 100:9.0f}% {connect:9.2f} {cpu_rtf:7.1f}x "
                  f"{w_cpu_rtf:12.1f}x  {verdict}")
    print_breakdown(paper("fast", s), args.repeat)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
