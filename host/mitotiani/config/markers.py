"""The marker calibration file (``camera.markers``): where each robot's ArUco marker sits
on its body, as `mitotiani calibrate markers` measured it (docs/vision.md).

    [[robots]]
    name = "r1"            # a robot of the config
    marker_id = 1          # the marker it carried when calibrated
    dx_m = 0.0021          # marker centre from the axle centre, forward
    dy_m = -0.0008         # ... and to the left
    rotation_deg = 1.3     # marker heading minus body heading

A robot the file does not list has its marker on the axle centre, as without a file.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import Field
from pydantic.dataclasses import dataclass

from mitotiani.config.errors import ConfigError
from mitotiani.config.files import read_toml, validate
from mitotiani.config.robots import RobotConfig
from mitotiani.config.types import TABLE, NonNegativeInteger, Number, Text

HEADER = ("# Marker placement on each robot, from `mitotiani calibrate markers` (docs/vision.md).\n"
          "# dx_m, dy_m: marker centre from the axle centre in the body frame (forward, left);\n"
          "# rotation_deg: marker heading minus body heading. Calibrate again after re-gluing.\n")


@dataclass(frozen=True, config=TABLE)
class MarkerEntry:
    name: Text
    marker_id: NonNegativeInteger
    dx_m: Number
    dy_m: Number
    rotation_deg: Annotated[Number, Field(ge=-180, le=180)]


@dataclass(frozen=True, config=TABLE)
class MarkersFile:
    robots: tuple[MarkerEntry, ...] = ()


def config_placements(cfg) -> np.ndarray | None:
    """(n, 3) marker placements of an ExperimentConfig's camera.markers (None: no file)."""
    path = cfg.camera.markers
    if path is None:
        return None
    if not Path(path).is_file():
        raise ConfigError("camera.markers", f"file {path} does not exist (write it with "
                          "`mitotiani calibrate markers`)", cfg.source)
    return load_markers(path, cfg.robots)


def load_markers(path: str | Path, robots: Sequence[RobotConfig]) -> np.ndarray:
    """(n, 3) dx, dy, rotation [m, m, rad] of each robot's marker, in the order of `robots`.
    Raises ConfigError naming the file and its key: an unknown robot, a robot listed twice,
    a marker id that is not the robot's (the file belongs to other markers), an offset
    that puts the marker off the robot's body."""
    data, source, _ = read_toml(path)
    entries = validate(MarkersFile, data, source, None).robots
    index = {r.name: i for i, r in enumerate(robots)}
    out = np.zeros((len(robots), 3))
    listed: dict[str, int] = {}
    for k, e in enumerate(entries):
        key = f"robots[{k}]"
        if e.name not in index:
            raise ConfigError(f"{key}.name", f"{e.name!r} is not a robot of the config (robots are "
                              f"{', '.join(index)}); calibrate the markers of this fleet", source)
        if e.name in listed:
            raise ConfigError(f"{key}.name", f"{e.name!r} is already listed at robots[{listed[e.name]}]",
                              source)
        listed[e.name] = k
        robot = robots[index[e.name]]
        if robot.marker_id is not None and e.marker_id != robot.marker_id:
            raise ConfigError(f"{key}.marker_id", f"{e.name} carries marker {robot.marker_id} in the "
                              f"config, not {e.marker_id}: a marker moved to another robot must be "
                              "calibrated again (mitotiani calibrate markers)", source)
        radius = robot.description.geometry.body_radius_m
        if math.hypot(e.dx_m, e.dy_m) > radius:
            raise ConfigError(f"{key}.dx_m", f"({e.dx_m:g}, {e.dy_m:g}) m puts the marker centre off "
                              f"the robot (body radius {radius:g} m): offsets are in metres", source)
        out[index[e.name]] = e.dx_m, e.dy_m, math.radians(e.rotation_deg)
    return out


def _toml_string(text: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    return '"' + "".join(f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7f or c in '"\\'
                         else c for c in text) + '"'


def markers_text(entries: Sequence[tuple[str, int, float, float, float]]) -> str:
    """The file's text for (name, marker id, dx m, dy m, rotation rad) per robot."""
    lines = [HEADER]
    for name, marker_id, dx, dy, rotation in entries:
        lines += ["[[robots]]", f"name = {_toml_string(name)}", f"marker_id = {int(marker_id)}",
                  f"dx_m = {dx:.6f}", f"dy_m = {dy:.6f}", f"rotation_deg = {math.degrees(rotation):.4f}", ""]
    return "\n".join(lines)
