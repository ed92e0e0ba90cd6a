"""Where a robot's marker sits on its body, from the camera's view of two moves.

A marker glued by hand sits (dx, dy) from the axle centre (body frame: x forward, y left)
and is turned by `rotation` from the body's heading. The localizer measures the marker's
pose; `axle_poses` turns it into the axle centre's. `estimate_placement` finds the
placement from marker poses recorded while the robot

1. spins in place (wheels at equal and opposite speeds): the body turns about a point O
   fixed on the floor, so the marker centre p = c + R(θm) q, with θm the marker's measured
   heading and q the vector from O to the marker in the marker's frame, constant. That model is
   linear in (c, q): one least-squares solve, well posed for any radius (a circle fit
   degenerates when the marker sits near the axle, the usual case);
2. drives a short straight line (wheels at equal speeds): the body point O moves along the
   body heading (no side slip), so the direction of O's travel, against θm, gives the
   rotation.

O is the axle centre only when both wheels are equal. With wheel radii r_L ≠ r_R the spin
turns about a point e = b (r_R - r_L) / (2 (r_R + r_L)) to the left of the axle, and the
straight line curves with κ = 2 (r_R - r_L) / (b (r_R + r_L)): so e = κ b² / 4, and the
line's measured curvature corrects the spin (0.3 mm for 0.15 mm of wheel tolerance).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import placement_kernel as _kernel
from .errors import VisionError
from .track import wrap

# Frames each move needs (after dropping unseen ones); a few seconds at 30 fps give ~100.
MIN_FRAMES = 15
# The heading the spin must sweep: one full turn averages out what depends on the
# marker's direction (detection errors that repeat with the heading).
MIN_SPIN_RAD = 2 * math.pi
# The line must travel this far: a 0.1 mm position error is then 0.06 deg of direction.
MIN_LINE_M = 0.1
# A spin whose centre wanders more than this (RMS) is not in place: wheels slipping, or
# the robot pushed; a line that turns more than this is not straight.
MAX_SPIN_RMS_M = 0.002
MAX_LINE_TURN_RAD = math.radians(20.0)


@dataclass(frozen=True)
class PlacementEstimate:
    dx_m: float                 # marker centre from the axle centre, forward
    dy_m: float                 # ... and to the left
    rotation_rad: float         # marker heading minus body heading, in (-pi, pi]
    spin_rad: float             # heading swept by the spin
    spin_rms_m: float           # residual of the spin's model, per frame
    line_m: float               # distance travelled on the line
    spin_centre_m: float        # the spin's centre left of the axle (unequal wheels)
    frames: tuple[int, int]     # frames used (spin, line)

    @property
    def placement(self) -> tuple[float, float, float]:
        return self.dx_m, self.dy_m, self.rotation_rad


def _pairs(poses, placement, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Poses (n, 3) as floats and their placements broadcast to them, shapes checked (the
    compiled loops do not check their bounds)."""
    p = np.asarray(poses, float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise VisionError(f"{what}: expected (n, 3) poses x, y, theta, got shape {p.shape}")
    d = np.asarray(placement, float)
    if d.shape == p.shape:      # the usual call: broadcast_to alone costs ~3 µs
        return p, d
    try:
        d = np.broadcast_to(d, p.shape)
    except ValueError:
        raise VisionError(f"{what}: placements of shape {np.shape(placement)} do not fit "
                          f"{p.shape} poses; give one (dx, dy, rotation) row per pose") from None
    return p, d


def marker_poses_from_axles(axle: np.ndarray, placement: np.ndarray) -> np.ndarray:
    """Where each marker is (n, 3) for axle-centre poses (n, 3) and each row's placement
    (n, 3: dx, dy, rotation): the inverse of ``axle_poses``; the simulator's camera sees this."""
    axle, placement = _pairs(axle, placement, "marker poses")
    out = np.empty(axle.shape)
    _kernel.marker_poses(axle, placement, out)
    return out


def axle_poses(marker_poses: np.ndarray, placement: np.ndarray) -> np.ndarray:
    """Axle-centre poses (n, 3) from marker poses (n, 3) and each row's placement
    (n, 3: dx, dy, rotation). NaN rows stay NaN; headings are wrapped to (-pi, pi]."""
    marker_poses, placement = _pairs(marker_poses, placement, "axle poses")
    out = np.empty(marker_poses.shape)
    _kernel.axle_poses(marker_poses, placement, out)
    return out


def _finite(poses: np.ndarray, what: str) -> np.ndarray:
    p = np.asarray(poses, float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise VisionError(f"{what}: expected (frames, 3) marker poses x, y, theta, got shape {p.shape}")
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) < MIN_FRAMES:
        raise VisionError(f"{what}: {len(p)} frames with the marker seen, at least {MIN_FRAMES} "
                          "needed: is the marker in view and lit, and did the drive run?")
    return p


def _spin(spin: np.ndarray) -> tuple[np.ndarray, float, float, int]:
    """q (turning point -> marker, in the marker frame), the RMS residual, the heading
    swept and the frames used."""
    p = _finite(spin, "spin")
    swept = float(np.ptp(np.unwrap(p[:, 2])))
    if swept < MIN_SPIN_RAD:
        raise VisionError(f"spin: the marker turned {math.degrees(swept):.0f} deg, at least "
                          f"{math.degrees(MIN_SPIN_RAD):.0f} needed to place it on the body: "
                          "spin longer, or check that the wheels turn")
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    one, zero = np.ones_like(c), np.zeros_like(c)
    # p = centre + R(theta) q, for x and y rows: unknowns (cx, cy, qx, qy).
    a = np.concatenate([np.column_stack([one, zero, c, -s]), np.column_stack([zero, one, s, c])])
    b = np.concatenate([p[:, 0], p[:, 1]])
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    rms = float(np.sqrt(np.mean((a @ sol - b) ** 2) * 2))
    if rms > MAX_SPIN_RMS_M:
        raise VisionError(f"spin: the robot did not turn in place (its centre moved {rms * 1e3:.1f} mm "
                          f"RMS, at most {MAX_SPIN_RMS_M * 1e3:g} expected): check for slipping "
                          "wheels or something touching the robot, and repeat")
    return sol[2:], rms, swept, len(p)


def estimate_placement(spin: np.ndarray, line: np.ndarray, *,
                       wheel_base_m: float) -> PlacementEstimate:
    """The marker's placement on the body from marker poses (frames, 3) of a spin in place
    (equal and opposite wheel speeds) and of a straight line driven forwards (equal wheel
    speeds), in the order they were taken; unseen frames (NaN) are skipped. Raises
    VisionError when the moves cannot determine it (too few frames, too little rotation,
    no travel, not in place, not straight)."""
    if not (math.isfinite(wheel_base_m) and wheel_base_m > 0):
        raise VisionError(f"wheel_base_m must be a positive length, got {wheel_base_m!r}")
    q, rms, swept, frames = _spin(spin)
    p = _finite(line, "line")
    theta = p[:, 2]
    cq, sq = np.cos(theta), np.sin(theta)
    # The turning point O of the spin, as each line frame sees it.
    o = p[:, :2] - np.column_stack([cq * q[0] - sq * q[1], sq * q[0] + cq * q[1]])
    step = np.diff(o, axis=0)
    travelled = float(np.hypot(*(o[-1] - o[0])))
    if travelled < MIN_LINE_M:
        raise VisionError(f"line: the robot moved {travelled * 1e3:.0f} mm, at least "
                          f"{MIN_LINE_M * 1e3:.0f} needed for its direction: drive it further, "
                          "or check that the wheels turn")
    unwrapped = np.unwrap(theta)
    turned = float(abs(unwrapped[-1] - unwrapped[0]))
    if turned > MAX_LINE_TURN_RAD:
        raise VisionError(f"line: the robot turned {math.degrees(turned):.0f} deg while driving "
                          f"straight (at most {math.degrees(MAX_LINE_TURN_RAD):.0f}): check its "
                          "wheels and tyres, and repeat")
    # O travels along the body heading: the principal axis of its points is the heading
    # at their mean arc length (where the line's regression of heading on distance is at
    # the mean heading), pointed the way the robot drove.
    centred = o - o.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    if axis @ (o[-1] - o[0]) < 0:
        axis = -axis
    s = np.concatenate([[0.0], np.cumsum(np.hypot(step[:, 0], step[:, 1]))])
    rotation = float(np.mean(unwrapped)) - math.atan2(axis[1], axis[0])
    # Curvature of the line (heading against distance) -> the spin's centre off the axle.
    kappa = float(np.polyfit(s, unwrapped, 1)[0])
    e = kappa * wheel_base_m ** 2 / 4
    # d = R(rotation) q + e: q is O -> marker in the marker frame, e is O from the axle.
    cr, sr = math.cos(rotation), math.sin(rotation)
    return PlacementEstimate(dx_m=float(cr * q[0] - sr * q[1]), dy_m=float(sr * q[0] + cr * q[1] + e),
                             rotation_rad=float(wrap(rotation)),
                             spin_rad=swept, spin_rms_m=rms, line_m=float(s[-1]),
                             spin_centre_m=float(e), frames=(frames, len(p)))
