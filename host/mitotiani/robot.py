"""The robot description file: one TOML per robot model, read once, shared by the
controller (geometry, limits), the firmware configuration (PID, link) and the simulator
(motor, encoder). The reference robot's values are documented assumptions."""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

REFERENCE_ROBOT = "mitotiani_v1"


class RobotDescriptionError(ValueError):
    """A robot description file is missing a key or has an invalid value."""


@dataclass(frozen=True)
class Geometry:
    wheel_radius_m: float
    wheel_base_m: float
    control_point_m: float
    height_m: float
    marker_size_m: float
    body_radius_m: float


@dataclass(frozen=True)
class Encoder:
    counts_per_motor_rev: int
    gear_ratio: float

    @property
    def counts_per_wheel_rev(self) -> float:
        return self.counts_per_motor_rev * self.gear_ratio

    @property
    def rad_per_count(self) -> float:
        return 2.0 * math.pi / self.counts_per_wheel_rev


@dataclass(frozen=True)
class Limits:
    max_wheel_speed_rad_s: float
    max_wheel_accel_rad_s2: float


@dataclass(frozen=True)
class Pid:
    rate_hz: float
    kp: float
    ki: float
    kd: float
    kff: float
    output_limit: float


@dataclass(frozen=True)
class Link:
    baud: int
    watchdog_ms: int
    telemetry_hz: float


@dataclass(frozen=True)
class Motor:
    battery_v: float
    resistance_ohm: float
    inductance_h: float
    back_emf_v_s_rad: float
    rotor_inertia_kg_m2: float
    viscous_n_m_s_rad: float
    coulomb_n_m: float
    gear_efficiency: float
    load_inertia_kg_m2: float


@dataclass(frozen=True)
class RobotDescription:
    name: str
    geometry: Geometry
    encoder: Encoder
    limits: Limits
    pid: Pid
    link: Link
    motor: Motor
    source: str = ""


_SECTIONS = {"geometry": Geometry, "encoder": Encoder, "limits": Limits, "pid": Pid,
             "link": Link, "motor": Motor}
# Values that must be strictly positive for the robot to make physical sense.
_POSITIVE = {"wheel_radius_m", "wheel_base_m", "height_m", "marker_size_m", "body_radius_m",
             "counts_per_motor_rev", "gear_ratio", "max_wheel_speed_rad_s",
             "max_wheel_accel_rad_s2", "rate_hz", "output_limit", "baud", "watchdog_ms",
             "telemetry_hz", "battery_v", "resistance_ohm", "back_emf_v_s_rad",
             "rotor_inertia_kg_m2", "gear_efficiency"}


def _section(cls: type, table: Any, where: str) -> Any:
    if not isinstance(table, dict):
        raise RobotDescriptionError(f"{where}: missing table [{cls.__name__.lower()}]")
    values = {}
    for f in fields(cls):
        key = f"{where}.{f.name}"
        if f.name not in table:
            raise RobotDescriptionError(f"{key}: missing (see host/mitotiani/data/{REFERENCE_ROBOT}.toml)")
        value = table[f.name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise RobotDescriptionError(f"{key}: expected a number, got {value!r}")
        if f.name in _POSITIVE and not value > 0:
            raise RobotDescriptionError(f"{key}: must be > 0, got {value!r}")
        values[f.name] = int(value) if f.type in ("int", int) else float(value)
    unknown = set(table) - {f.name for f in fields(cls)}
    if unknown:
        raise RobotDescriptionError(f"{where}: unknown key(s) {sorted(unknown)}")
    return cls(**values)


def parse_robot(data: dict, source: str = "<dict>") -> RobotDescription:
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise RobotDescriptionError(f"{source}: 'name' must be a non-empty string")
    parts = {key: _section(cls, data.get(key), f"{source}:{key}") for key, cls in _SECTIONS.items()}
    return RobotDescription(name=name, source=source, **parts)


def load_robot(path_or_name: str | Path = REFERENCE_ROBOT) -> RobotDescription:
    """Load a robot description from a TOML path, or a bundled one by name."""
    path = Path(path_or_name)
    if path.suffix == ".toml" or path.exists():
        if not path.exists():
            raise RobotDescriptionError(f"robot description {path} does not exist")
        text, source = path.read_text(), str(path)
    else:
        res = resources.files("mitotiani.data") / f"{path_or_name}.toml"
        if not res.is_file():
            raise RobotDescriptionError(
                f"no bundled robot description named {path_or_name!r}; give a .toml path")
        text, source = res.read_text(), f"{path_or_name}.toml"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotDescriptionError(f"{source}: not valid TOML: {exc}") from exc
    return parse_robot(data, source)
