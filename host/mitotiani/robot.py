"""The robot description file: one TOML per robot model, read once, shared by the
controller (geometry, limits), the firmware configuration (PID, link) and the simulator
(motor, encoder). The reference robot's values are documented assumptions."""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, make_dataclass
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
    battery_internal_ohm: float     # the pack's: cells, protection board, switch, wires


@dataclass(frozen=True)
class Tyre:
    """Tyre on the floor. The weight each wheel carries is the mass share the plant
    already moves with it (motor.load_inertia_kg_m2 = m R^2)."""

    floor_friction: float           # mu: the most traction a wheel has is mu x its load
    rolling_resistance: float       # C_rr: resisting force = C_rr x the wheel's load


# How a toleranced value is drawn: "normal" with sigma = tolerance / 3 (the Cp = 1 process
# convention: a tolerance band is +-3 sigma of production), clipped at the tolerance, or
# "uniform" within the tolerance.
DISTRIBUTIONS = ("normal", "uniform")


@dataclass(frozen=True)
class Tolerances:
    """How far one build of this robot may be from the values above (half-widths; *_rel
    are fractions of the nominal value). Zero everywhere is a robot built exactly as
    described. Only the simulator reads them, to draw each simulated robot as built."""

    distribution: str = "normal"
    wheel_radius_m: float = 0.0        # each wheel
    wheel_base_m: float = 0.0
    back_emf_rel: float = 0.0          # each motor; k is also its torque constant
    resistance_rel: float = 0.0        # each motor
    friction_rel: float = 0.0          # each motor: Coulomb and viscous together
    gear_efficiency_rel: float = 0.0   # each gearbox
    marker_offset_m: float = 0.0       # marker centre from the axle centre, each axis
    marker_rotation_rad: float = 0.0   # marker heading from the body heading
    marker_height_m: float = 0.0
    battery_v: float = 0.0             # each robot's own pack, at its own charge
    battery_internal_rel: float = 0.0  # and its internal resistance (age, charge, temperature)
    rolling_resistance_rel: float = 0.0   # each wheel: tyre, hub

    @property
    def zero(self) -> bool:
        return all(getattr(self, f.name) == 0.0 for f in fields(self) if f.name != "distribution")


@dataclass(frozen=True)
class RobotDescription:
    name: str
    geometry: Geometry
    encoder: Encoder
    limits: Limits
    pid: Pid
    link: Link
    motor: Motor
    tyre: Tyre
    source: str = ""
    tolerances: Tolerances = Tolerances()


_SECTIONS = {"geometry": Geometry, "encoder": Encoder, "limits": Limits, "pid": Pid,
             "link": Link, "motor": Motor, "tyre": Tyre}
# Values that must be strictly positive for the robot to make physical sense.
_POSITIVE = {"wheel_radius_m", "wheel_base_m", "height_m", "marker_size_m", "body_radius_m",
             "counts_per_motor_rev", "gear_ratio", "max_wheel_speed_rad_s",
             "max_wheel_accel_rad_s2", "rate_hz", "output_limit", "baud", "watchdog_ms",
             "telemetry_hz", "battery_v", "resistance_ohm", "back_emf_v_s_rad",
             "rotor_inertia_kg_m2", "gear_efficiency", "floor_friction", "inductance_h"}
# Values that may be zero (an ideal part) but never negative.
_NON_NEGATIVE = {"viscous_n_m_s_rad", "coulomb_n_m", "load_inertia_kg_m2", "battery_internal_ohm",
                 "rolling_resistance"}


def _section(cls: type, table: Any, where: str, positive: set[str] = _POSITIVE) -> Any:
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
        if f.name in positive and not value > 0:
            raise RobotDescriptionError(f"{key}: must be > 0, got {value!r}")
        if f.name in _NON_NEGATIVE and not value >= 0:
            raise RobotDescriptionError(f"{key}: must be >= 0, got {value!r}")
        values[f.name] = int(value) if f.type in ("int", int) else float(value)
    unknown = set(table) - {f.name for f in fields(cls)}
    if unknown:
        raise RobotDescriptionError(f"{where}: unknown key(s) {sorted(unknown)}")
    return cls(**values)


# The numeric keys of [tolerances], read as any other section.
_ToleranceNumbers = make_dataclass(
    "tolerances", [(f.name, float) for f in fields(Tolerances) if f.name != "distribution"], frozen=True)


def _tolerances(table: Any, where: str) -> Tolerances:
    """The optional [tolerances] table: without it the robot is built exactly; with it,
    every key is given (as in the other sections) and no value is negative."""
    if table is None:
        return Tolerances()
    if not isinstance(table, dict):
        raise RobotDescriptionError(f"{where}: expected a table [tolerances]")
    dist = table.get("distribution")
    if dist not in DISTRIBUTIONS:
        raise RobotDescriptionError(f"{where}.distribution: expected one of {list(DISTRIBUTIONS)}, got {dist!r}")
    numbers = {k: v for k, v in table.items() if k != "distribution"}
    tol = _section(_ToleranceNumbers, numbers, where, positive=set())   # zero: built exactly
    for f in fields(tol):
        value = getattr(tol, f.name)
        if value < 0:
            raise RobotDescriptionError(f"{where}.{f.name}: must be >= 0, got {value!r}")
        if f.name.endswith("_rel") and not value < 1:
            raise RobotDescriptionError(f"{where}.{f.name}: a fraction of the nominal value, must be < 1, got {value!r}")
    return Tolerances(distribution=dist, **{f.name: getattr(tol, f.name) for f in fields(tol)})


def parse_robot(data: dict, source: str = "<dict>") -> RobotDescription:
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise RobotDescriptionError(f"{source}: 'name' must be a non-empty string")
    parts = {key: _section(cls, data.get(key), f"{source}:{key}") for key, cls in _SECTIONS.items()}
    return RobotDescription(name=name, source=source, tolerances=_tolerances(
        data.get("tolerances"), f"{source}:tolerances"), **parts)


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
