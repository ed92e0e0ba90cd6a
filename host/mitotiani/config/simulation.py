"""``[simulation]``: the firmware backend, how poses reach the controller, the simulated
Bluetooth link and the faults to inject."""
from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator
from pydantic.dataclasses import dataclass

from mitotiani.config.errors import Below
from mitotiani.config.timed import Fault
from mitotiani.config.types import TABLE, Flag, NonNegative

BACKENDS = ("sil", "pil")
POSE_MODES = ("fast", "rendered")
# "toleranced": each simulated robot is drawn as built from its description's tolerances
# (docs/robot.md), as unequal as a lab's home-made robots; "nominal": all built exactly.
FLEETS = ("toleranced", "nominal")
# Simulated Bluetooth link (the simulator's LinkConfig); the baud comes from the robot.
LINK_KEYS = ("latency_min_s", "latency_max_s", "drop_prob", "corrupt_prob")
# LinkConfig's defaults, for the check of a latency range given by one end only.
_LATENCY_DEFAULTS_S = (0.025, 0.040)


@dataclass(frozen=True, config=TABLE)
class SimulationConfig:
    backend: Literal[BACKENDS] = "sil"
    pose_mode: Literal[POSE_MODES] = "fast"
    pose_noise_m: NonNegative = 0.001
    # Only the keys given, passed on as LinkConfig(**link).
    link: dict[Literal[LINK_KEYS], NonNegative] = Field(default_factory=dict)
    faults: tuple[Fault, ...] = ()
    fleet: Literal[FLEETS] = "toleranced"
    # Bodies are discs that cannot overlap (sim contacts.py); off, they pass through.
    contacts: Flag = False
    # The workspace edge is a wall the bodies cannot cross (with or without `contacts`).
    walls: Flag = False

    @field_validator("link")
    @classmethod
    def _plausible(cls, link: dict[str, float]) -> dict[str, float]:
        low, high = _LATENCY_DEFAULTS_S
        if link.get("latency_min_s", low) > link.get("latency_max_s", high):
            raise Below("latency_max_s", "must be >= latency_min_s")
        for k in ("drop_prob", "corrupt_prob"):
            if link.get(k, 0.0) > 1:
                raise Below(k, "is a probability per byte, in [0, 1]")
        return link
