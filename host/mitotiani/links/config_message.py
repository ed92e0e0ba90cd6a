"""The run-time config message built from a robot description file."""
from __future__ import annotations

import dataclasses

from mitotiani import protocol
from mitotiani.robot import RobotDescription, load_robot


def config_from_robot(robot: RobotDescription | None = None) -> protocol.Config:
    robot = robot or load_robot()
    return protocol.Config(
        kp=robot.pid.kp, ki=robot.pid.ki, kd=robot.pid.kd, kff=robot.pid.kff,
        max_wheel_speed=robot.limits.max_wheel_speed_rad_s,
        max_wheel_accel=robot.limits.max_wheel_accel_rad_s2,
        watchdog_ms=robot.link.watchdog_ms,
        telemetry_hz=int(round(robot.link.telemetry_hz)),
    )


def config_field_name(index: int) -> str:
    """Schema name of config field ``index`` as the robot reports it in config_reply."""
    names = [f.name for f in dataclasses.fields(protocol.Config)]
    if 0 <= index < len(names):
        return names[index]
    return f"<field index {index}, config has {len(names)} fields>"
