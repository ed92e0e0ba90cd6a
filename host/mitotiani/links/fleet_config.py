"""Which robots to talk to: the [[robots]] tables of a config file, or bare URLs.

The tables are read by the experiment config's own model (mitotiani.config.robots) and
every other table is ignored, so a full experiment config and a three-line lab file both
work; marker ids are optional here (no camera is involved).
"""
from __future__ import annotations

from pathlib import Path

from pydantic import ConfigDict, Field
from pydantic.dataclasses import dataclass

from mitotiani.config import ConfigError, RobotConfig, Robots, read_toml, validate
from mitotiani.robot import RobotDescription, load_robot

# The same robot entry and error as the experiment config's; the old names stay importable.
RobotEntry = RobotConfig
FleetConfigError = ConfigError


@dataclass(frozen=True, config=ConfigDict(extra="ignore"))
class _Fleet:
    robots: Robots = Field((), validate_default=True)


def parse_robots(data: dict, source: str = "<dict>", base: Path | None = None) -> list[RobotConfig]:
    return list(validate(_Fleet, data, source, base).robots)


def load_robots(path: str | Path) -> list[RobotConfig]:
    data, source, base = read_toml(path)
    return parse_robots(data, source, base)


def robots_from_urls(urls: list[str], description: RobotDescription | None = None) -> list[RobotConfig]:
    """One entry per URL, named robot1, robot2, ... in the order given."""
    desc = description or load_robot()
    seen: dict[str, int] = {}
    for i, url in enumerate(urls):
        if url in seen:
            raise ConfigError("--port", f"{url} given twice (positions {seen[url] + 1} and {i + 1})")
        seen[url] = i
    return [RobotConfig(f"robot{i + 1}", url, None, desc) for i, url in enumerate(urls)]
