"""Real-time factor of the simulated world (real SIL firmware, plant, links) driving
constant wheel setpoints, for the paper's 4 robots and for 100 robots.

Measured: simulated seconds per wall second of the lockstep loop a host runs at 30 Hz
(write one setpoint frame per robot, world.advance(1/30), read what arrived).
Baselines, measured in the same run:
  * "1 ms steps": the same world advanced in 1 ms steps (a host polling at 1 kHz);
  * "numpy plant": the same world or plant with the vectorised numpy plant (the test
    oracle, tests/sim/plant_oracle.py) instead of the compiled period (plant/kernel.py):
    the measurement that keeps the compiled one on the simulator's path;
  * "Euler plant": the plant alone integrated by explicit Euler at 10 us (the step the
    0.16 ms electrical time constant needs), vs our exact zero-order-hold plant step.
Each number is the best of 3 repetitions (the machine may be shared).
Run: .venv/bin/python benchmarks/sim_plant.py [--seconds S]
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np
import serial

from mitotiani import protocol as P
from mitotiani.robot import load_robot
from mitotiani_sim.plant import MotorModel, Plant
from mitotiani_sim.world import World

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.sim.helpers import SetpointSigner  # noqa: E402  (the signing the links do)


REPEATS = 3


def oracle_plant_class():
    """The numpy plant, from the tests (it is not part of the simulator)."""
    path = Path(__file__).resolve().parents[1] / "tests" / "sim" / "plant_oracle.py"
    spec = importlib.util.spec_from_file_location("plant_oracle", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.OraclePlant


def world_rtf(n: int, seconds: float, dt: float, compiled: bool = True) -> float:
    grid = np.stack(np.meshgrid(np.linspace(-1.5, 1.5, 10), np.linspace(-0.8, 0.8, 10)), -1).reshape(-1, 2)
    poses = np.column_stack([grid[:n], np.zeros(n)])
    with World(poses, names=[f"bench{i}" for i in range(n)]) as world:
        if not compiled:                           # at rest, so the swap changes nothing else
            world.plant = oracle_plant_class()(world.robot, poses)
        ports = [serial.serial_for_url(world.port_url(i), timeout=0) for i in range(n)]
        for p in ports:
            p.write(P.encode(P.Hello(P.FINGERPRINT)))
        signing = [SetpointSigner() for _ in ports]  # signed as the links sign them
        frame_every = max(1, int(round((1 / 30) / dt)))
        seq = [0]

        def run(sim_s):
            for k in range(int(round(sim_s / dt))):
                if k % frame_every == 0:
                    seq[0] = (seq[0] + 1) & 0xFF
                    for p, sg in zip(ports, signing):
                        p.write(sg.setpoint(9.0, 7.0, seq=seq[0]))
                        sg.read(p.read(4096))
                world.advance(dt)

        run(1.0)                                   # handshake, spin-up
        wall = float("inf")
        for _ in range(REPEATS):                   # best of: the machine may be shared
            t0 = time.perf_counter()
            run(seconds)
            wall = min(wall, time.perf_counter() - t0)
        moving = np.abs(world.wheel_speeds()).min()
        assert moving > 5.0, f"robots are not driving (min wheel speed {moving:.2f} rad/s)"
    return seconds / wall


def euler_plant_rtf(n: int, seconds: float) -> float:
    """The naive baseline: explicit Euler on the same motor equations, 10 us steps."""
    m = MotorModel.from_robot(load_robot())
    x = np.zeros((2 * n, 3))
    v = np.full(2 * n, 0.5 * m.battery_v)
    h = 1e-5
    t0 = time.perf_counter()
    for _ in range(int(seconds / h)):
        i, w = x[:, 0], x[:, 1]
        di = (v - m.resistance_ohm * i - m.k * w) / m.inductance_h
        dw = (m.k * i - m.viscous * w - m.coulomb * np.sign(w)) / m.inertia
        x[:, 2] += h * w
        x[:, 0] += h * di
        x[:, 1] += h * dw
    return seconds / (time.perf_counter() - t0)


def zoh_plant_rtf(n: int, seconds: float, compiled: bool = True) -> float:
    plant = (Plant if compiled else oracle_plant_class())(load_robot(), np.zeros((n, 3)))
    duty = np.full((n, 2), 0.5)
    t, wall = 0, float("inf")
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(int(seconds * 100)):
            plant.step(duty, t, 10_000)
            t += 10_000
        wall = min(wall, time.perf_counter() - t0)
    return seconds / wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per 4-robot measurement")
    a = ap.parse_args()
    print("world real-time factor (simulated s per wall s), real SIL firmware, 30 Hz host loop")
    for n, sim_s in ((4, a.seconds), (100, a.seconds / 10)):
        fast = world_rtf(n, sim_s, 1 / 30)
        base = world_rtf(n, sim_s / 4, 1e-3)
        npy = world_rtf(n, sim_s / 2, 1 / 30, compiled=False)
        print(f"  {n:3d} robots: {fast:7.1f}x real time ({1e6 / 30 / fast:6.0f} us per frame)"
              f" | baseline '1 ms steps' {base:7.1f}x, ratio {fast / base:5.2f}"
              f" | baseline 'numpy plant' {npy:6.1f}x, ratio {fast / npy:5.2f}")
    print("plant only (motors + encoders + kinematics), real-time factor, 10 ms periods")
    for n in (4, 100, 1000):
        zoh = zoh_plant_rtf(n, 5.0 * min(1.0, 100 / n))
        npy = zoh_plant_rtf(n, 1.0 * min(1.0, 100 / n), compiled=False)
        euler = euler_plant_rtf(n, 0.2)
        print(f"  {n:4d} robots: compiled {zoh:7.1f}x | baseline 'numpy plant' {npy:6.1f}x, ratio {zoh / npy:5.1f}"
              f" | baseline 'Euler plant' 10 us {euler:5.2f}x, ratio {zoh / euler:5.0f}")


if __name__ == "__main__":
    main()
