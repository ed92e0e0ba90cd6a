"""Cycles of one firmware control tick on the ATmega328P, and the CPU load at 100 Hz,
measured two ways in simavr:

1. the tick itself (Drive::tick: speed estimation + setpoint slew + PID, both wheels),
   timed with Timer1 at clk/1 in a benchmark build (firmware/targets/avr/bench);
2. in the real robot image, driven over its UART and encoder pins by the PIL harness,
   from read_encoders() entry to set_outputs() return (adds the ISR-safe encoder reads
   and the PWM writes).

Baseline (same run): the tick with the motors off (estimation only, PID skipped).
Also the encoder interrupt's cycles per edge (same benchmark build), and the load it adds
at a few wheel speeds (937.5 edges per wheel revolution).
Budgets: tick <= 2,000 cycles, load <= 5 %, flash <= 8 KB, static RAM <= 512 B.

    .venv/bin/python benchmarks/firmware_tick_cycles.py
"""
from __future__ import annotations

import math
import sys

import numpy as np

import mitotiani.protocol as proto
from mitotiani.firmware import AVR_FLASH_BUDGET, AVR_RAM_BUDGET, build_avr
from mitotiani.robot import load_robot

F_CPU = 16_000_000
TICK_BUDGET_CYCLES = 2000
LOAD_BUDGET = 0.05
SECONDS = 3.0


def wheel_edges(angles: list[float], speeds: tuple[float, float], t0: int, t1: int,
                rad_per_count: float, counts: list[int]) -> np.ndarray:
    """Quadrature edges of both wheels turning at constant speeds from t0 to t1 (us)."""
    from mitotiani_sim.plant import EDGE_DTYPE, GRAY
    rows = []
    for wheel, w in enumerate(speeds):
        start = angles[wheel]
        angles[wheel] += w * (t1 - t0) * 1e-6
        c0, c1 = math.floor(start / rad_per_count), math.floor(angles[wheel] / rad_per_count)
        step = 1 if c1 > c0 else -1
        for c in range(c0, c1, step):
            boundary = (c + 1 if step > 0 else c) * rad_per_count
            counts[wheel] += step
            rows.append((int(t0 + (boundary - start) / w * 1e6), wheel, int(GRAY[counts[wheel] % 4])))
    rows.sort()
    out = np.zeros(len(rows), dtype=EDGE_DTYPE)
    if rows:
        arr = np.array(rows, dtype=np.int64)
        out["t_us"], out["wheel"], out["ab"] = arr[:, 0], arr[:, 1], arr[:, 2]
    return out


def run(elf, speeds: tuple[float, float], drive: bool):
    """Tick statistics over SECONDS of emulated time with the wheels at `speeds`."""
    from mitotiani_sim.pil.backend import PilBackend
    rad_per_count = load_robot().encoder.rad_per_count
    robot = PilBackend(robot_id=1, elf=elf)
    try:
        # Bytes sent while the MCU is still starting up are lost (as on a real board, where
        # the host retries its hello): let it boot first.
        t = 50_000
        robot.advance(t, wheel_edges([0.0, 0.0], (0.0, 0.0), 0, t, rad_per_count, [0, 0]))
        if drive:
            robot.uart_write(proto.encode(proto.Hello(fingerprint=proto.FINGERPRINT)))
        angles, counts = [0.5 * rad_per_count] * 2, [0, 0]
        for k in range(int(SECONDS * 50)):  # 20 ms steps, setpoints at 50 Hz
            if drive:
                robot.uart_write(proto.encode(proto.Setpoint(left=speeds[0], right=speeds[1]), k % 256))
            t1 = t + 20_000
            robot.advance(t1, wheel_edges(angles, speeds, t, t1, rad_per_count, counts))
            robot.uart_read()
            t = t1
        return robot.tick_cycles(), robot.outputs()
    finally:
        robot.close()


def isolated_ticks() -> dict[str, tuple[int, int, int]]:
    """{case: (ticks, mean, max)} from the Timer1-timed benchmark build."""
    import re
    import subprocess
    from mitotiani.firmware.build import build_tick_bench
    elf = build_tick_bench()
    out = subprocess.run(["simavr", "-m", "atmega328p", "-f", str(F_CPU), str(elf)],
                         capture_output=True, text=True, timeout=120)
    out = out.stdout + out.stderr  # simavr prints the UART on stderr
    out = re.sub(r"\x1b\[[0-9;]*m", "", out)
    return {m.group(1): (int(m.group(2)), int(m.group(3)), int(m.group(4)))
            for m in re.finditer(r"^(\w[\w.]*) (\d+) (\d+) (\d+)", out, re.MULTILINE)}


def main() -> int:
    rate = load_robot().pid.rate_hz
    ok = True
    iso = isolated_ticks()
    base = iso.get("tick_motors_off_still")
    print(f"1. Drive::tick alone (Timer1-timed benchmark build, {rate:g} Hz)")
    print(f"{'case':28s} {'n':>5s} {'mean cyc':>9s} {'max cyc':>8s} {'x base':>7s} {'max/budget':>10s} {'CPU load':>9s}")
    for name, (n, mean, mx) in iso.items():
        load = mean * rate / F_CPU
        if not name.startswith(("tick", "pid", "estimator", "shaper")):
            continue
        if name.startswith("tick"):
            ok &= mx <= TICK_BUDGET_CYCLES and load <= LOAD_BUDGET
        ratio = f"{mean / base[1]:7.2f}" if base and name.startswith("tick") else f"{'':7s}"
        print(f"{name:28s} {n:5d} {mean:9d} {mx:8d} {ratio} {mx / TICK_BUDGET_CYCLES:10.0%} {load:9.2%}")
    isr = iso.get("encoder_isr_per_edge")
    if isr:
        counts_per_rad = 1.0 / load_robot().encoder.rad_per_count
        print(f"\nencoder interrupt: {isr[1]} cycles per edge (max {isr[2]}); load with both wheels at")
        for w in (1.0, 5.0, 10.0, 25.0):
            edges = 2 * w * counts_per_rad
            print(f"  {w:4.0f} rad/s: {edges:6.0f} edges/s -> {isr[1] * edges / F_CPU:6.2%} CPU"
                  f"  (+ tick {iso['tick_driving_5'][1] * rate / F_CPU:.2%})")
    print()
    image = build_avr(check_budget=False)
    print(f"AVR image {image.elf}")
    print(f"  flash       {image.flash_bytes:6d} B  budget {AVR_FLASH_BUDGET} B  "
          f"({image.flash_fraction:.0%} of budget)")
    print(f"  static RAM  {image.ram_bytes:6d} B  budget {AVR_RAM_BUDGET} B  "
          f"({image.ram_fraction:.0%} of budget)")
    try:
        import mitotiani_sim.pil.backend  # noqa: F401
        idle, _ = run(image.elf, (0.0, 0.0), drive=False)
    except (ImportError, OSError, FileNotFoundError) as exc:
        print(f"simavr harness unavailable ({exc}); install simavr libsimavr-dev libelf-dev")
        return 1
    rows = [("baseline: motors off, wheels still", idle, None)]
    for label, speeds in (("driving, 5 rad/s both wheels", (5.0, 5.0)),
                          ("driving, 20 / -20 rad/s", (20.0, -20.0))):
        stats, duty = run(image.elf, speeds, drive=True)
        rows.append((label, stats, duty))
    print(f"\n2. control tick in the robot image at {rate:g} Hz (PIL harness, {SECONDS:g} s per case)")
    print(f"{'case':38s} {'ticks':>6s} {'mean cyc':>9s} {'max cyc':>8s} {'x base':>7s} "
          f"{'max/budget':>10s} {'CPU load':>9s}")
    for label, s, duty in rows:
        ratio = s.mean_cycles / idle.mean_cycles if idle.mean_cycles else float("nan")
        load = s.mean_cycles * rate / F_CPU
        print(f"{label:38s} {s.ticks:6d} {s.mean_cycles:9.0f} {s.max_cycles:8d} {ratio:7.2f} "
              f"{s.max_cycles / TICK_BUDGET_CYCLES:10.0%} {load:9.2%}"
              + (f"   duty {duty[0]:+.2f} {duty[1]:+.2f}" if duty else ""))
    print(f"\nbudget (part 1, the tick as the budget defines it): <= {TICK_BUDGET_CYCLES} cycles, "
          f"load <= {LOAD_BUDGET:.0%}: " + ("met" if ok else "NOT met"))
    print("part 2 adds the ISR-safe encoder reads, the PWM writes and any encoder interrupt "
          "that lands inside the tick (its max); telemetry encoding runs outside the tick")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
