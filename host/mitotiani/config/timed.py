"""What happens to one robot for a while: ``[[perturbations]]`` (its reference forced to a
point) and ``[[simulation.faults]]`` (its marker hidden, its radio silent)."""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BeforeValidator, ValidationInfo, model_validator
from pydantic.dataclasses import dataclass

from mitotiani.config.errors import Below
from mitotiani.config.types import TABLE, NonNegative, Number, Point, context

FAULT_KINDS = ("occlude", "link_drop")


def _agent(value: object, info: ValidationInfo) -> object:
    """A robot name or its 1-based number (the paper's ξ_3 is agent 3) -> its 0-based index.

    Built in Python (no robots in the context) the value is the 0-based index already."""
    names = context(info).get("robot_names")
    if names is None:
        return value
    if isinstance(value, str):
        if value in names:
            return names.index(value)
        raise ValueError(f"no robot named {value!r} (robots are {', '.join(names)})")
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= len(names):
        raise ValueError(f"must be a robot name or a number 1..{len(names)}, got {value!r}")
    return value - 1


Agent = Annotated[int, BeforeValidator(_agent)]


class _Interval:
    """t0 < t1, and t0 inside the run."""
    t0: float
    t1: float

    @model_validator(mode="after")
    def _interval(self, info: ValidationInfo):
        if not self.t1 > self.t0:
            raise Below("t1", f"must be after t0 ({self.t0:g} s), got {self.t1:g} s")
        duration = context(info).get("duration_s")
        if duration is not None and self.t0 >= duration:
            raise Below("t0", f"starts after the run ends ({duration:g} s)")
        return self


@dataclass(frozen=True, config=TABLE)
class Perturbation(_Interval):
    agent: Agent                # 0-based robot index
    t0: NonNegative
    t1: Number
    reference: Point


@dataclass(frozen=True, config=TABLE)
class Fault(_Interval):
    kind: Literal[FAULT_KINDS]  # "occlude" (marker hidden) or "link_drop" (radio silent)
    agent: Agent
    t0: NonNegative
    t1: Number
