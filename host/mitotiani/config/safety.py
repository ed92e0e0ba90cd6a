"""``[safety]``: the safety filter between the formation controller and the DDR mapping
(mitotiani.control.safety, docs/safety.md). Off by default: a run without
this table, or with ``enabled = false``, is the run it was before the filter existed."""
from __future__ import annotations

from pydantic.dataclasses import dataclass

from mitotiani.config.types import TABLE, Flag, NonNegative, Positive


@dataclass(frozen=True, config=TABLE)
class SafetyConfig:
    enabled: Flag = False
    # Clearance kept between bodies and from the workspace edge, on top of the body discs
    # enlarged by the control-point offset ℓ: it absorbs what neither the barrier nor its
    # lag model (`lag` below) covers: pose noise, the fleet's tolerances, PID lag beyond a frame.
    # 0.05 m still lets the paper's path (|y| up to 1.0 m) run inside its 2.32 m workspace.
    margin_m: NonNegative = 0.05
    # Barrier rate: ḣ ≥ −γ h. γ × frame period ≤ 1 keeps the sampled pair barrier safe;
    # a smaller γ approaches more slowly, which lagging robots follow better
    # (scripts/safety_study.py before the lag model: γ = 4 collided more than γ = 2).
    gamma_per_s: Positive = 2.0
    # Pairs farther apart than this are not constrained. 0: the smallest radius beyond
    # which no pair can ever constrain a command within the wheel limits (computed).
    sensing_radius_m: NonNegative = 0.0
    # Keep the control points inside the workspace rectangle (less the enlarged disc).
    boundary: Flag = True
    # Model the loop's lag (docs/safety.md, "The lag"): the wheels slew at the robot's
    # max_wheel_accel_rad_s2 (the filtered command asks only what they reach in a frame),
    # and the barriers are on the points predicted over command_latency_s, from a command
    # sent to the robot acting on it (the HC-05's 25-40 ms: its worst). false: neither.
    lag: Flag = True
    command_latency_s: NonNegative = 0.040
