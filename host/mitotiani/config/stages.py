"""``[stages]``: the convergence stage (from the random starts to the formation) and the
tracking stage after it; what the robots follow in the first one (docs/experiments.md)."""
from __future__ import annotations

from typing import Literal

from pydantic.dataclasses import dataclass

from mitotiani.config.types import TABLE, NonNegative, Positive

DEFAULT_CONVERGE_S = 5.0
# paper.toml's stage (docs/experiments.md, The two stages). A run too short for a stage up to
# this long was cut short, so the refusal names its duration; a longer stage was asked for.
SHIPPED_CONVERGE_S = 10.0
# "track": stage 1 chases the moving formation; "held": the formation stands still at its
# pose of t = converge_s during stage 1 (mitotiani.control.stages).
CONVERGE_MODES = ("track", "held")


@dataclass(frozen=True, config=TABLE)
class Stages:
    converge_s: NonNegative = DEFAULT_CONVERGE_S  # 1: converge from random starts; 2: track
    converge_mode: Literal[CONVERGE_MODES] = "track"
    # Gain of stage 1 [1/s] (stage 2 uses controller.alpha): at α = 0.25 the common error
    # mode needs 16 s to fall by e⁻⁴; at 2 the tail after the speed-limited approach is
    # ~1 s. Set it to controller.alpha for one gain throughout (the first runs' protocol).
    converge_alpha: Positive = 2.0
