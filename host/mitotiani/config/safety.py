"""``[safety]``: the safety filter between the formation controller and the DDR mapping
(mitotiani.control.safety, docs/control.md "Safety filter"). Off by default: a run without
this table, or with ``enabled = false``, is the run it was before the filter existed."""
from __future__ import annotations

from pydantic.dataclasses import dataclass

from mitotiani.config.types import TABLE, Flag, NonNegative, Positive


@dataclass(frozen=True, config=TABLE)
class SafetyConfig:
    enabled: Flag = False
    # Clearance kept between bodies and from the workspace edge, on top of the body discs
    # enlarged by the control-point offset ℓ; it absorbs latency and pose noise.
    margin_m: NonNegative = 0.03
    # Barrier rate: ḣ ≥ −γ h. γ × frame period ≤ 1 keeps the sampled pair barrier safe.
    gamma_per_s: Positive = 4.0
    # Pairs farther apart than this are not constrained. 0: the smallest radius beyond
    # which no pair can ever constrain a command within the wheel limits (computed).
    sensing_radius_m: NonNegative = 0.0
    # Keep the control points inside the workspace rectangle (less the enlarged disc).
    boundary: Flag = True
