"""Cycles of one firmware control tick on the ATmega328P, and the CPU load at 100 Hz,
measured in simavr, each against its budget with a met/missed verdict:

1. the tick as the budget defines it (Drive::tick: speed estimation + setpoint handling
   + PID, both wheels), timed with Timer1 at clk/1 in a benchmark build
   (firmware/targets/avr/bench, build.toml [tick_bench]); also the encoder interrupt's
   cycles per edge there;
2. the tick in the real robot image, driven over its UART and encoder pins by the PIL
   harness, from read_encoders() entry to set_outputs() return (adds the ISR-safe
   encoder reads and their widening, the PWM writes, and interrupts landing inside);
3. the TOTAL CPU load of the robot image with both wheels at 5, 10 and 25 rad/s (937.5
   edges per wheel revolution) while it takes setpoints at 50 Hz and sends telemetry at
   its default rate: control ticks + every interrupt (encoders, UART, clock), counted
   once each (interrupts inside a tick are not added twice).

Baseline (same run): the tick with the motors off (estimation only, PID skipped), and
the image idle (motors off, wheels still) for the total load.
Budgets: tick <= 2,000 cycles, total load <= 5 %, flash <= 8 KB, static RAM <= 512 B.

    .venv/bin/python benchmarks/firmware_tick_cycles.py
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

import mitotiani.protocol as proto
from mitotiani.firmware import AVR_FLASH_BUDGET, AVR_RAM_BUDGET, build_avr
from mitotiani.robot import load_robot

F_CPU = 16_000_000
TICK_BUDGET_CYCLES = 2000
LOAD_BUDGET = 0.05
ISR_TARGET_CYCLES = 80  # per edge: what keeps 25 rad/s on both wheels under the load budget
SECONDS = 3.0
LOAD_SPEEDS = (5.0, 10.0, 25.0)


def verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def wheel_edges(angles: np.ndarray, speeds: tuple[float, float], t0: int, t1: int) -> np.ndarray:
    """Quadrature edges of both wheels turning at constant speeds (rad/s) from t0 to t1 (us);
    `angles` (wheel radians) carry each wheel's position from call to call."""
    from mitotiani_sim.plant import edges_between
    encoder = load_robot().encoder
    start = angles.copy()
    angles += np.asarray(speeds) * ((t1 - t0) * 1e-6)
    # the simulator's encoder works on motor-shaft angles: constant speed is linear in time,
    # so one sample interval spanning the whole step interpolates the edge times exactly
    shaft = np.stack([start, angles]) * encoder.gear_ratio
    edges, _ = edges_between(shaft, t0, t1 - t0, encoder.counts_per_motor_rev)
    return edges


@dataclass(frozen=True)
class ImageRun:
    """What the robot image did over SECONDS after boot (deltas, not since reset)."""
    ticks: int
    tick_mean: float
    tick_max: int
    busy_cycles: int       # ticks + interrupts, each cycle once
    total_cycles: int
    interrupts: dict       # vector -> cycles
    duty: tuple

    @property
    def load(self) -> float:
        return self.busy_cycles / self.total_cycles


def run(elf, speeds: tuple[float, float], drive: bool) -> ImageRun:
    """The image over SECONDS of emulated time with the wheels at `speeds`."""
    from mitotiani_sim.pil.backend import PilBackend
    rad_per_count = load_robot().encoder.rad_per_count
    robot = PilBackend(robot_id=1, elf=elf)
    try:
        # Bytes sent while the MCU is still starting up are lost (as on a real board, where
        # the host retries its hello): let it boot first.
        t = 50_000
        robot.advance(t, wheel_edges(np.zeros(2), (0.0, 0.0), 0, t))
        if drive:
            robot.uart_write(proto.encode(proto.Hello(fingerprint=proto.FINGERPRINT)))
        tick0, isr0, cyc0 = robot.tick_cycles(), robot.interrupt_cycles(), robot.core_state()[2]
        angles = np.full(2, 0.5 * rad_per_count)  # half a count in: no edge right at the start
        for k in range(int(SECONDS * 50)):  # 20 ms steps, setpoints at 50 Hz
            if drive:
                robot.uart_write(proto.encode(proto.Setpoint(left=speeds[0], right=speeds[1]), k % 256))
            t1 = t + 20_000
            robot.advance(t1, wheel_edges(angles, speeds, t, t1))
            robot.uart_read()
            t = t1
        tick1, isr1, cyc1 = robot.tick_cycles(), robot.interrupt_cycles(), robot.core_state()[2]
        ticks = tick1.ticks - tick0.ticks
        if ticks == 0:
            raise RuntimeError(f"{elf}: the PIL harness timed no control tick (are read_encoders() and "
                               "set_outputs() still functions of their own? see mitotiani_sim.pil.symbols)")
        tick_sum = tick1.mean_cycles * tick1.ticks - tick0.mean_cycles * tick0.ticks
        isr = {n: c - isr0.cycles.get(n, 0) for n, c in isr1.cycles.items()}
        inside = isr1.cycles_inside_ticks - isr0.cycles_inside_ticks
        busy = int(round(tick_sum)) + sum(isr.values()) - inside
        return ImageRun(ticks, tick_sum / ticks if ticks else 0.0, tick1.max_cycles, busy,
                        cyc1 - cyc0, isr, robot.outputs() if drive else None)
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
    counts_per_rad = 1.0 / load_robot().encoder.rad_per_count
    verdicts = []
    iso = isolated_ticks()
    base = iso.get("tick_motors_off_still")
    print(f"1. the tick as the budget defines it: Drive::tick alone (estimation + setpoint "
          f"handling + PID, both wheels; Timer1-timed benchmark build, {rate:g} Hz)")
    print(f"{'case':28s} {'n':>5s} {'mean cyc':>9s} {'max cyc':>8s} {'x base':>7s} {'max/budget':>10s} {'CPU load':>9s}")
    worst = 0
    for name, (n, mean, mx) in iso.items():
        if not name.startswith(("tick", "pid", "estimator", "shaper")):
            continue
        if name.startswith("tick"):
            worst = max(worst, mx)
        ratio = f"{mean / base[1]:7.2f}" if base and name.startswith("tick") else f"{'':7s}"
        print(f"{name:28s} {n:5d} {mean:9d} {mx:8d} {ratio} {mx / TICK_BUDGET_CYCLES:10.0%} "
              f"{mean * rate / F_CPU:9.2%}")
    verdicts.append(("tick (part 1), max", f"{worst} cycles", f"<= {TICK_BUDGET_CYCLES}",
                     worst <= TICK_BUDGET_CYCLES))
    a, b, isr = (iso.get(k) for k in ("encoder_isr_a_edge", "encoder_isr_b_edge", "encoder_isr_per_edge"))
    if isr:
        print(f"\nencoder interrupt (incl. entry and exit): {isr[1]} cycles per edge on average "
              f"(A edge {a[1]}, B edge {b[1]}; max {isr[2]})")
        verdicts.append(("encoder interrupt, mean per edge", f"{isr[1]} cycles", f"<= {ISR_TARGET_CYCLES}",
                         isr[1] <= ISR_TARGET_CYCLES))
    print()
    image = build_avr(check_budget=False)
    print(f"AVR image {image.elf}")
    print(f"  flash       {image.flash_bytes:6d} B  budget {AVR_FLASH_BUDGET} B  "
          f"({image.flash_fraction:.0%} of budget)")
    print(f"  static RAM  {image.ram_bytes:6d} B  budget {AVR_RAM_BUDGET} B  "
          f"({image.ram_fraction:.0%} of budget)")
    verdicts.append(("flash", f"{image.flash_bytes} B", f"<= {AVR_FLASH_BUDGET}",
                     image.flash_bytes <= AVR_FLASH_BUDGET))
    verdicts.append(("static RAM", f"{image.ram_bytes} B", f"<= {AVR_RAM_BUDGET}",
                     image.ram_bytes <= AVR_RAM_BUDGET))
    try:
        import mitotiani_sim.pil.backend  # noqa: F401
        idle = run(image.elf, (0.0, 0.0), drive=False)
    except (ImportError, OSError, FileNotFoundError) as exc:
        print(f"simavr harness unavailable ({exc}); install simavr libsimavr-dev libelf-dev")
        return 1
    rows = [("baseline: motors off, wheels still", 0.0, idle)]
    for w in LOAD_SPEEDS:
        rows.append((f"driving, {w:g} rad/s both wheels", w, run(image.elf, (w, w), drive=True)))
    print(f"\n2. the tick in the robot image at {rate:g} Hz (PIL harness, read_encoders() to "
          f"set_outputs(), interrupts inside included; {SECONDS:g} s per case)")
    print(f"{'case':38s} {'ticks':>6s} {'mean cyc':>9s} {'max cyc':>8s} {'x base':>7s} "
          f"{'max/budget':>10s} {'CPU load':>9s}")
    for label, _, r in rows:
        ratio = r.tick_mean / idle.tick_mean if idle.tick_mean else float("nan")
        print(f"{label:38s} {r.ticks:6d} {r.tick_mean:9.0f} {r.tick_max:8d} {ratio:7.2f} "
              f"{r.tick_max / TICK_BUDGET_CYCLES:10.0%} {r.tick_mean * rate / F_CPU:9.2%}"
              + (f"   duty {r.duty[0]:+.2f} {r.duty[1]:+.2f}" if r.duty else ""))
    print("\n3. TOTAL CPU load of the robot image: ticks + all interrupts, each cycle once "
          "(setpoints at 50 Hz, telemetry at its default rate)")
    print(f"{'case':38s} {'edges/s':>8s} {'ticks':>7s} {'encoders':>9s} {'UART':>7s} {'other':>7s} "
          f"{'TOTAL':>7s} {'x base':>7s}")
    for label, w, r in rows:
        enc = sum(c for n, c in r.interrupts.items() if n in ("INT0", "INT1", "PCINT2"))
        uart = sum(c for n, c in r.interrupts.items() if n.startswith("USART"))
        other = sum(r.interrupts.values()) - enc - uart
        tot = r.total_cycles
        print(f"{label:38s} {2 * w * counts_per_rad:8.0f} {r.tick_mean * r.ticks / tot:7.2%} "
              f"{enc / tot:9.2%} {uart / tot:7.2%} {other / tot:7.2%} {r.load:7.2%} "
              f"{r.load / idle.load:7.2f}")
        if w:
            verdicts.append((f"TOTAL CPU load at {w:g} rad/s", f"{r.load:.2%}", f"<= {LOAD_BUDGET:.0%}",
                             r.load <= LOAD_BUDGET))
    print("\nbudgets")
    for what, value, limit, ok in verdicts:
        print(f"  {what:36s} {value:>12s}  {limit:>8s}  {verdict(ok)}")
    return 0 if all(ok for *_, ok in verdicts) else 1


if __name__ == "__main__":
    sys.exit(main())
