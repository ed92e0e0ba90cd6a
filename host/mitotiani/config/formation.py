"""``[formation]``: the shape the robots hold and the path its centre follows (eq. 15)."""
from __future__ import annotations

from typing import Literal

from pydantic import ValidationInfo, model_validator
from pydantic.dataclasses import dataclass

from mitotiani.config.errors import Below
from mitotiani.config.types import TABLE, NonNegative, Number, Point, Positive, context

FORMATIONS = ("paper_circle", "offsets")


@dataclass(frozen=True, config=TABLE)
class FormationConfig:
    kind: Literal[FORMATIONS] = "paper_circle"
    center_amplitude_m: NonNegative = 0.7   # x_c = A cos(w t), y_c = A sin(w t)  (eq. 15)
    center_rate_rad_s: Number = 0.2
    radius_m: Positive = 0.3                # r; for "offsets" a scale applied to the offsets
    rotation_rate_rad_s: Number = 0.6       # dθ_f/dt
    offsets: tuple[Point, ...] | None = None

    @model_validator(mode="after")
    def _offsets_per_robot(self, info: ValidationInfo):
        if self.kind != "offsets":
            if self.offsets is not None:
                raise Below("offsets", 'only used with kind = "offsets"')
            return self
        n = context(info).get("n")
        if self.offsets is None or (n is not None and len(self.offsets) != n):
            raise Below("offsets", f"must list one [x, y] offset per robot ({n})")
        return self
