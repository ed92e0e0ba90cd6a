"""Writes firmware/core/robot_defaults.h from a robot description, so the firmware's
power-up configuration is the one the host and the simulator read (one source of truth).

    python -m mitotiani.firmware.defaults [ROBOT]      # rewrite the header
    python -m mitotiani.firmware.defaults --check      # exit 1 when the header is stale
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from mitotiani.robot import REFERENCE_ROBOT, RobotDescription, load_robot


def render(robot: RobotDescription) -> str:
    counts_per_wheel_rev = robot.encoder.counts_per_wheel_rev
    mrad_us_per_count = round(2.0 * math.pi / counts_per_wheel_rev * 1e9)
    pid, lim, link = robot.pid, robot.limits, robot.link

    def f(x: float) -> str:
        return f"{float(x)!r}f"

    rows = [
        ("float", "kPidRateHz", f(pid.rate_hz), "control (PID) rate"),
        ("float", "kKp", f(pid.kp), "duty per rad/s"),
        ("float", "kKi", f(pid.ki), "duty per rad"),
        ("float", "kKd", f(pid.kd), "duty per rad/s^2"),
        ("float", "kKff", f(pid.kff), "duty per rad/s of setpoint"),
        ("float", "kOutputLimit", f(pid.output_limit), "PWM duty limit"),
        ("float", "kMaxWheelSpeedRadS", f(lim.max_wheel_speed_rad_s), "setpoint clamp"),
        ("float", "kMaxWheelAccelRadS2", f(lim.max_wheel_accel_rad_s2), "setpoint slew limit"),
        ("uint32_t", "kBaud", f"{link.baud}UL", "UART baud (HC-05 data mode)"),
        ("uint16_t", "kWatchdogMs", f"{link.watchdog_ms}", "link silence -> motors off"),
        ("uint8_t", "kTelemetryHz", f"{round(link.telemetry_hz)}", "telemetry rate"),
        ("uint16_t", "kCountsPerMotorRev", f"{robot.encoder.counts_per_motor_rev}",
         "x4 edges of both channels"),
        ("float", "kGearRatio", f(robot.encoder.gear_ratio), "motor revolutions per wheel revolution"),
        ("uint32_t", "kMradUsPerCount", f"{mrad_us_per_count}UL",
         f"2*pi/{counts_per_wheel_rev:g} rad per count, in mrad*us"),
    ]
    body = "\n".join(f"constexpr {t} {n} = {v};  // {doc}" for t, n, v, doc in rows)
    return (
        f"// GENERATED from {robot.source} by `python -m mitotiani.firmware.defaults`; do not edit.\n"
        "// The firmware's power-up configuration; the host may change most of it at run\n"
        "// time with a config message. tests/firmware checks that this file is current.\n"
        "#pragma once\n#include <stdint.h>\n\n"
        "namespace mitotiani {\nnamespace defaults {\n\n"
        f"{body}\n\n"
        "}  // namespace defaults\n}  // namespace mitotiani\n"
    )


def header_path() -> Path:
    from mitotiani.firmware.build import firmware_dir
    return firmware_dir() / "core" / "robot_defaults.h"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", nargs="?", default=REFERENCE_ROBOT)
    parser.add_argument("--check", action="store_true", help="fail when the header is stale")
    args = parser.parse_args(argv)
    text = render(load_robot(args.robot))
    path = header_path()
    if args.check:
        if not path.exists() or path.read_text() != text:
            print(f"{path} is stale: run python -m mitotiani.firmware.defaults", file=sys.stderr)
            return 1
        return 0
    path.write_text(text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
