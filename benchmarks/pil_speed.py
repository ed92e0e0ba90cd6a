"""Processor-in-the-loop speed and the firmware's cycle budget, measured on the real AVR
image in simavr.

1. Emulation speed: simulated seconds per wall second of the whole world (plant, link,
   sim:// ports, protocol host) with every robot an emulated ATmega328P, for 1 and 4
   robots; baselines measured in the same run: real time (1.0) and the same world on the
   SIL library. Also the emulator alone (no world), to show where the time goes.
   And the whole 4-robot PIL world with its firmware stepped from a thread pool
   (World(parallel=True)) against the same world stepped serially (parallel=False).
2. Cycles per control tick, measured in the emulator from the entry of the tick to its
   return (interrupts taken meanwhile included), and the CPU load that makes at the
   control rate; then every interrupt (vector to RETI) per second, and the total of
   both; baseline: the 16 MHz core (the tick period is 16 MHz / rate).

Run: .venv/bin/python benchmarks/pil_speed.py [--seconds 5]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mitotiani import protocol as P  # noqa: E402
from mitotiani.robot import load_robot  # noqa: E402
from mitotiani_sim.pil.backend import F_CPU_HZ, PilBackend  # noqa: E402
from mitotiani_sim.plant import EDGE_DTYPE  # noqa: E402
from mitotiani_sim.world import World  # noqa: E402
from tests.pil.host import Host  # noqa: E402

FRAME_S = 1 / 30


def world_speed(backend: str, n: int, seconds: float, setpoint=(12.0, 9.0),
                parallel: bool | None = None) -> tuple[float, list]:
    """Simulated s per wall s of a world streaming setpoints to n robots at 30 Hz.
    parallel: the World's own choice (None) or forced serial/threaded firmware stepping."""
    robot = load_robot()
    poses = [[0.3 * i, 0.0, 0.0] for i in range(n)]
    with World(poses, robot=robot, names=[f"b{backend}{i}" for i in range(n)], backend=backend,
               parallel=parallel) as world:
        hosts = [Host(world, i) for i in range(n)]
        for h in hosts:
            h.hello()
        world.advance(0.2)
        for h in hosts:  # their identity: a session to sign the setpoints for
            h.run(FRAME_S)
        frames = int(round(seconds / FRAME_S))
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(frames):
            for h in hosts:
                h.seq = (h.seq + 1) & 0xFF
                sp = P.Setpoint(*setpoint)
                h.port.write(P.encode(h.signer.sign(sp, h.seq) if h.signer else sp, seq=h.seq))
            world.advance(FRAME_S)
            for h in hosts:
                h.decoder.feed(h.port.read(65536))
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        fws = list(world.backends)
        cycles = [(fw.tick_cycles(), fw.interrupt_cycles(), fw.core_state()[2]) for fw in fws] \
            if backend == "pil" else []
        return (frames * FRAME_S / wall, frames * FRAME_S / cpu), cycles


def bare_emulator_speed(seconds: float, wheel_speed: float) -> float:
    """The emulator alone: 10 ms advances with encoder edges of a wheel turning at
    wheel_speed rad/s on both sides, no plant, no link."""
    robot = load_robot()
    fw = PilBackend(robot_id=1)
    counts_per_s = max(wheel_speed / robot.encoder.rad_per_count, 1e-9)
    gray = np.array([0, 1, 3, 2], dtype=np.uint8)
    period = 10_000
    steps = int(seconds * 100)
    n_edges, t_edge = 0, 0.0
    batches = []
    for k in range(1, steps + 1):
        t_end = k * period
        times = []
        while t_edge + 1e6 / counts_per_s <= t_end:
            t_edge += 1e6 / counts_per_s
            times.append(int(t_edge))
        e = np.zeros(2 * len(times), EDGE_DTYPE)
        e["t_us"] = np.repeat(times, 2)
        e["wheel"] = np.tile([0, 1], len(times))
        e["ab"] = np.repeat(gray[(n_edges + 1 + np.arange(len(times))) % 4], 2)
        n_edges += len(times)
        batches.append((t_end, e))
    t0 = time.perf_counter()
    for t_end, e in batches:
        fw.advance(t_end, e)
    wall = time.perf_counter() - t0
    fw.close()
    return seconds / wall


def threaded_speedup(seconds: float, n: int = 4, threads: int = 2) -> float:
    """n MCUs advanced period by period from `threads` threads against one thread (ctypes
    releases the GIL during mt_pil_advance): what a world stepping robots in parallel
    would gain."""
    from concurrent.futures import ThreadPoolExecutor
    none = np.zeros(0, EDGE_DTYPE)
    fws = [PilBackend(robot_id=i) for i in range(n)]
    steps = int(seconds * 100)
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        for fw in fws:
            fw.advance(k * 10_000, none)
    one = time.perf_counter() - t0
    with ThreadPoolExecutor(threads) as pool:
        t0 = time.perf_counter()
        for k in range(steps + 1, 2 * steps + 1):
            list(pool.map(lambda fw: fw.advance(k * 10_000, none), fws))
        many = time.perf_counter() - t0
    for fw in fws:
        fw.close()
    return one / many


def cpu_budget(seconds: float, setpoint):
    """(tick cycles, interrupt cycles, emulated cycles) of one robot driven at `setpoint`."""
    _, cycles = world_speed("pil", 1, seconds, setpoint)
    return cycles[0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per measurement")
    args = ap.parse_args()
    s = args.seconds
    rate = load_robot().pid.rate_hz

    print(f"== emulation speed ({s:g} simulated s each; baseline: real time = 1.0x, and SIL in this run)")
    print("   (per wall second, and per CPU second of this process: the latter ignores other load)")
    for n in (1, 4):
        (sil, sil_cpu), _ = world_speed("sil", n, s)
        (pil, pil_cpu), _ = world_speed("pil", n, s)
        print(f"  {n} robot(s): PIL {pil:6.2f}x real time ({pil_cpu:5.2f}x per CPU s)   "
              f"SIL {sil:7.1f}x ({sil_cpu:6.1f}x)   PIL is {sil_cpu / pil_cpu:5.1f}x slower than SIL")
    for speed in (0.0, 25.0):
        bare = bare_emulator_speed(s, speed)
        print(f"  emulator alone, wheels at {speed:4.1f} rad/s: {bare:6.2f}x real time per MCU")
    print(f"  4 MCUs stepped from 2 threads: {threaded_speedup(min(s, 2.0)):4.2f}x faster than from one "
          "(baseline: the same 4 MCUs from one thread)")
    (serial_rtf, serial_cpu), _ = world_speed("pil", 4, s, parallel=False)
    (par_rtf, par_cpu), _ = world_speed("pil", 4, s, parallel=True)
    print(f"  4-robot PIL world, parallel=True: {par_rtf:6.2f}x real time ({par_cpu:5.2f}x per CPU s); "
          f"parallel=False: {serial_rtf:6.2f}x ({serial_cpu:5.2f}x) -> parallel is "
          f"{par_rtf / serial_rtf:4.2f}x faster in wall time (baseline: parallel=False, this run)")

    period = F_CPU_HZ / rate
    print(f"== CPU on the real image (baseline: the 16 MHz core; tick period {period:,.0f} cycles at {rate:g} Hz)")
    for sp in ((0.0, 0.0), (8.0, -8.0), (25.0, 25.0)):
        tick, isr, total = cpu_budget(min(s, 3.0), sp)
        print(f"  setpoint {sp[0]:5.1f}/{sp[1]:5.1f} rad/s: tick {tick.mean_cycles:6.0f} cycles mean "
              f"({tick.mean_cycles / 16:5.1f} us), {tick.max_cycles:5d} max -> tick load "
              f"{tick.cpu_load(rate):6.2%} mean, {tick.max_cycles / period:6.2%} worst")
        per_s = {name: c * F_CPU_HZ / total for name, c in isr.cycles.items()}
        parts = ", ".join(f"{name} {isr.count[name] * F_CPU_HZ / total:5.0f}/s {c / F_CPU_HZ:5.2%}"
                          for name, c in sorted(per_s.items(), key=lambda kv: -kv[1]))
        busy = tick.mean_cycles * tick.ticks + isr.total_cycles - isr.cycles_inside_ticks
        print(f"      interrupts: {parts}")
        print(f"      tick + interrupts: {busy / total:6.2%} of the core")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
