"""Safety counts of a run, from its log: collisions, the closest approach, boundary
violations, saturated wheels, frames the safety filter acted, contacts the simulator felt.

Bodies are discs of the robot description's body_radius_m about the axle centre, found
from the logged control point and heading (centre = P − ℓ (cos θ, sin θ)). The logged poses
are measured (camera, or noisy true poses in fast mode): a pair whose measured discs overlap
by less than COLLISION_TOL_M counts as touching, not as a collision. They are the poses
the controller used, predicted across the camera latency from the commands sent: a robot
held back by a contact is believed to have driven on by speed × latency, so a simulated
run with contacts counts overlaps that its contact events (the truth there) did not have.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mitotiani.robot import RobotDescriptionError, load_robot
from mitotiani.runner.log import RunData

COLLISION_TOL_M = 0.002       # a few times the pose noise
_SATURATED = 1.0 - 1e-9       # the mapping scales the faster wheel to the limit exactly


@dataclass(frozen=True)
class SafetyRow:
    run: str
    collisions: int           # episodes: a pair's discs start to overlap (by > the tolerance)
    collision_frames: int     # frames with at least one overlapping pair
    min_clearance_m: float    # smallest gap between two bodies (negative: overlap)
    boundary_frames: int      # frames with a body past the workspace edge
    saturated_frames: int     # frames with a wheel setpoint at the wheel speed limit
    filtered_frames: int      # frames the safety filter changed a command
    contacts: int             # contact events logged by the simulator


def _robots(run: RunData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body radius, ℓ and wheel speed limit per robot, from the descriptions in the meta."""
    body, ell, limit = [], [], []
    for r in run.meta.get("config", {}).get("robots", []) or [{}] * len(run.robots):
        try:
            desc = load_robot(r.get("description_source") or r.get("description") or "mitotiani_v1")
        except (RobotDescriptionError, OSError):
            desc = load_robot()
        body.append(desc.geometry.body_radius_m)
        ell.append(desc.geometry.control_point_m)
        limit.append(desc.limits.max_wheel_speed_rad_s)
    return np.array(body), np.array(ell), np.array(limit)


def safety_row(run: RunData) -> SafetyRow:
    body, ell, limit = _robots(run)
    x, y, theta = run.col("x"), run.col("y"), run.col("theta")       # (T, n), NaN unseen
    cx, cy = x - ell * np.cos(theta), y - ell * np.sin(theta)
    n = cx.shape[1] if cx.ndim == 2 else 0
    i, j = np.triu_indices(n, 1)
    with np.errstate(invalid="ignore"):
        gap = np.hypot(cx[:, i] - cx[:, j], cy[:, i] - cy[:, j]) - (body[i] + body[j])
        overlap = gap < -COLLISION_TOL_M                              # NaN compares False
        onsets = overlap & ~np.vstack([np.zeros((1, len(i)), bool), overlap[:-1]])
        w, h = (run.meta.get("config", {}).get("workspace_m") or (np.inf, np.inf))
        outside = (np.abs(cx) + body > w / 2 + COLLISION_TOL_M) | \
                  (np.abs(cy) + body > h / 2 + COLLISION_TOL_M)
        peak = np.maximum(np.abs(run.col("wl_cmd")), np.abs(run.col("wr_cmd")))
        saturated = peak >= limit * _SATURATED
    finite = gap[np.isfinite(gap)]
    kinds = [e.get("kind") for e in run.events]
    return SafetyRow(run=run.name, collisions=int(onsets.sum()),
                     collision_frames=int(overlap.any(axis=1).sum()),
                     min_clearance_m=float(finite.min()) if finite.size else float("nan"),
                     boundary_frames=int(outside.any(axis=1).sum()),
                     saturated_frames=int(saturated.any(axis=1).sum()),
                     filtered_frames=kinds.count("safety_filter"),
                     contacts=kinds.count("contact"))


def markdown(rows: list[SafetyRow]) -> str:
    """The safety table of table.md."""
    out = ["## Safety\n",
           f"Bodies are discs of the robot's body radius about the axle centre, from the "
           f"logged (measured) poses; overlaps under {COLLISION_TOL_M * 1000:g} mm count as "
           "touching. Frames: camera frames with at least one robot concerned.\n",
           "| run | collisions | collision frames | min clearance [mm] | boundary frames | "
           "saturated frames | filtered frames | contacts |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        gap = "n/a" if not np.isfinite(r.min_clearance_m) else f"{r.min_clearance_m * 1000:.1f}"
        out.append(f"| {r.run} | {r.collisions} | {r.collision_frames} | {gap} | "
                   f"{r.boundary_frames} | {r.saturated_frames} | {r.filtered_frames} | "
                   f"{r.contacts} |")
    return "\n".join(out) + "\n"
