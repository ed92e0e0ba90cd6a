"""``[[robots]]``: which robots take part, the port to reach each, the ArUco marker it
carries, its robot description and its MAC key. The one model of these tables: the experiment config
and the links' fleet config (mitotiani.links.fleet_config) both read them through it."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import (AfterValidator, BeforeValidator, Field, InstanceOf, ValidationInfo,
                      field_validator)
from pydantic.dataclasses import dataclass

from mitotiani.config.errors import Below
from mitotiani.config.types import TABLE, NonNegativeInteger, Text, context
from mitotiani.keys import KeystoreError, RobotKey, resolve_key
from mitotiani.robot import REFERENCE_ROBOT, RobotDescription, RobotDescriptionError, load_robot


def _description(value: object, info: ValidationInfo) -> object:
    """A bundled robot's name or a .toml path (relative to the config file) -> its description."""
    if isinstance(value, RobotDescription):
        return value
    if not isinstance(value, str) or not value:
        raise ValueError(f"must be a bundled robot name or a .toml path, got {value!r}")
    base = context(info).get("base")
    if value.endswith(".toml") and base is not None and not Path(value).is_absolute():
        value = str(Path(base) / value)
    try:
        return load_robot(value)
    except RobotDescriptionError as exc:
        raise ValueError(str(exc)) from exc
    except OSError as exc:
        raise ValueError(f"cannot read robot description {value}: {exc.strerror}") from exc


def _key(value: object, info: ValidationInfo) -> object:
    """A key name of the keystore or a .key file (relative to the config file) -> where the
    key is, once it is found readable: a missing key stops the config, not the run."""
    if value is None or isinstance(value, RobotKey):
        return value
    try:
        return resolve_key(value, context(info).get("base"))
    except KeystoreError as exc:
        raise ValueError(f"robot {info.data.get('name', '?')}: {exc}") from None


@dataclass(frozen=True, config=TABLE)
class RobotConfig:
    name: Text
    port: str = Field(None, validate_default=True)    # any pyserial URL; sim://<name> if left out
    marker_id: NonNegativeInteger | None = None       # required by an experiment, not by links
    description: Annotated[InstanceOf[RobotDescription], BeforeValidator(_description)] = \
        Field(REFERENCE_ROBOT, validate_default=True)
    # The robot's MAC key (docs/keys.md); None: the public test key of an unkeyed robot.
    key: Annotated[InstanceOf[RobotKey] | None, BeforeValidator(_key)] = None

    @field_validator("port", mode="before")
    @classmethod
    def _port(cls, value: object, info: ValidationInfo) -> object:
        if value is None:
            return f"sim://{info.data.get('name', '')}"
        if not isinstance(value, str) or not value:
            raise ValueError("must be a port URL string (/dev/rfcomm0, COM5, "
                             f"socket://host:port, sim://name), got {value!r}")
        return value


def _unique(robots: tuple[RobotConfig, ...]) -> tuple[RobotConfig, ...]:
    if not robots:
        raise ValueError("at least one [[robots]] table (name, port, marker_id) is required")
    names: dict[str, int] = {}
    markers: dict[int, int] = {}
    for i, r in enumerate(robots):
        if r.name in names:
            raise Below(f"[{i}].name", f"robot name {r.name!r} already used by robots[{names[r.name]}]")
        names[r.name] = i
        if r.marker_id is not None:
            if r.marker_id in markers:
                raise Below(f"[{i}].marker_id", f"marker id {r.marker_id} already used by "
                                                f"robots[{markers[r.marker_id]}]")
            markers[r.marker_id] = i
    return robots


# The [[robots]] list: at least one, names and marker ids unique.
Robots = Annotated[tuple[RobotConfig, ...], AfterValidator(_unique)]
