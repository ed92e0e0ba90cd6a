"""Which robots to talk to: the [[robots]] tables of an experiment config, or bare URLs.

Reads only ``[[robots]]`` (keys ``name``, ``port``, ``marker_id``, ``description``, the same
keys as mitotiani.runner.config) and ignores every other table, so a full experiment config
and a three-line lab file both work.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from mitotiani.robot import RobotDescription, RobotDescriptionError, load_robot

_KEYS = {"name", "port", "marker_id", "description"}


class FleetConfigError(ValueError):
    """A robots table that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class RobotEntry:
    name: str
    port: str                  # any pyserial URL; default sim://<name>
    marker_id: int | None
    description: RobotDescription


def _fail(source: str, key: str, reason: str) -> FleetConfigError:
    return FleetConfigError(f"{source}: {key}: {reason}")


def parse_robots(data: dict, source: str = "<dict>", base: Path | None = None) -> list[RobotEntry]:
    items = data.get("robots")
    if not isinstance(items, list) or not items:
        raise _fail(source, "robots", "at least one [[robots]] table with name and port is required")
    entries: list[RobotEntry] = []
    names: dict[str, int] = {}
    markers: dict[int, int] = {}
    for i, item in enumerate(items):
        key = f"robots[{i}]"
        if not isinstance(item, dict):
            raise _fail(source, key, "expected a table")
        unknown = set(item) - _KEYS
        if unknown:
            raise _fail(source, key, f"unknown key(s) {sorted(unknown)}; known: {sorted(_KEYS)}")
        name = item.get("name")
        if not isinstance(name, str) or not name:
            raise _fail(source, f"{key}.name", f"must be a non-empty string, got {name!r}")
        if name in names:
            raise _fail(source, f"{key}.name", f"robot name {name!r} already used by robots[{names[name]}]")
        names[name] = i
        port = item.get("port", f"sim://{name}")
        if not isinstance(port, str) or not port:
            raise _fail(source, f"{key}.port", f"must be a port URL string, got {port!r}")
        marker = item.get("marker_id")
        if marker is not None:
            if isinstance(marker, bool) or not isinstance(marker, int) or marker < 0:
                raise _fail(source, f"{key}.marker_id", f"must be an integer >= 0, got {marker!r}")
            if marker in markers:
                raise _fail(source, f"{key}.marker_id", f"marker id {marker} already used by robots[{markers[marker]}]")
            markers[marker] = i
        ref = item.get("description", "mitotiani_v1")
        if not isinstance(ref, str):
            raise _fail(source, f"{key}.description", f"must be a robot name or .toml path, got {ref!r}")
        if ref.endswith(".toml") and base is not None and not Path(ref).is_absolute():
            ref = str(base / ref)
        try:
            desc = load_robot(ref)
        except RobotDescriptionError as exc:
            raise _fail(source, f"{key}.description", str(exc)) from exc
        entries.append(RobotEntry(name, port, marker, desc))
    return entries


def load_robots(path: str | Path) -> list[RobotEntry]:
    path = Path(path)
    if not path.is_file():
        raise FleetConfigError(f"config file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise FleetConfigError(f"{path}: not valid TOML: {exc}") from exc
    return parse_robots(data, str(path), path.parent)


def robots_from_urls(urls: list[str], description: RobotDescription | None = None) -> list[RobotEntry]:
    """One entry per URL, named robot1, robot2, ... in the order given."""
    desc = description or load_robot()
    seen: dict[str, int] = {}
    for i, url in enumerate(urls):
        if url in seen:
            raise FleetConfigError(f"--port {url} given twice (positions {seen[url] + 1} and {i + 1})")
        seen[url] = i
    return [RobotEntry(f"robot{i + 1}", url, None, desc) for i, url in enumerate(urls)]
