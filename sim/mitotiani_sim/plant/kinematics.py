"""Differential-drive kinematics (eq. 10), integrated exactly for piecewise-constant v, w.

For constant v and w over a sub-step of length h the robot moves on a circular arc:
    dtheta = w h,   chord = v h sinc(dtheta / 2),   heading of the chord = theta + dtheta/2
which is exact (not a first-order approximation) and has no special case for w = 0."""
from __future__ import annotations

import numpy as np


def wrap(angle: np.ndarray) -> np.ndarray:
    """Wrap to (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


def arc_steps(pose: np.ndarray, d_left: np.ndarray, d_right: np.ndarray,
              wheel_base: float) -> tuple[np.ndarray, np.ndarray]:
    """Per sub-step displacement and heading for ground travel d_left, d_right [m] per wheel
    per sub-step, shape (K, n), from pose (n, 3). Returns (chords as complex x + iy, shape
    (K, n); unwrapped heading after each sub-step, shape (K, n))."""
    ds = 0.5 * (d_left + d_right)                       # arc length
    dth = (d_right - d_left) * (1.0 / wheel_base)       # heading change
    heading = np.cumsum(dth, axis=0)
    heading += pose[:, 2]
    half = 0.5 * dth
    half = np.where(half == 0.0, 1e-20, half)           # sin(x)/x at 0 is 1 (as np.sinc does)
    chord = ds * np.sin(half) / half
    return chord * np.exp(1j * (heading - half)), heading


def path_from_steps(pose: np.ndarray, steps: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Poses after each sub-step, shape (K, n, 3), heading wrapped to (-pi, pi]."""
    xy = np.cumsum(steps, axis=0)
    path = np.empty(steps.shape + (3,))
    path[..., 0] = pose[:, 0] + xy.real
    path[..., 1] = pose[:, 1] + xy.imag
    path[..., 2] = wrap(heading)
    return path


def integrate_arcs(pose: np.ndarray, d_left: np.ndarray, d_right: np.ndarray,
                   wheel_base: float) -> np.ndarray:
    """Poses after each of K sub-steps with ground travel d_left, d_right [m] per wheel per
    sub-step, shape (K, n). pose: (n, 3) [x, y, theta]. Returns the path, shape (K, n, 3)
    (heading wrapped to (-pi, pi]); the last row is the final pose."""
    return path_from_steps(pose, *arc_steps(pose, d_left, d_right, wheel_base))


def final_pose(pose: np.ndarray, steps: np.ndarray, heading: np.ndarray) -> np.ndarray:
    xy = steps.sum(axis=0)
    out = np.empty_like(pose)
    out[:, 0] = pose[:, 0] + xy.real
    out[:, 1] = pose[:, 1] + xy.imag
    out[:, 2] = wrap(heading[-1])
    return out


def arc_pose(pose: np.ndarray, v, w, t: float) -> np.ndarray:
    """Closed-form pose after moving with constant v, w for t seconds (reference solution):
    v/w (sin(th + w t) - sin th) written as v t sinc(w t / 2) cos(th + w t / 2), stable at w = 0."""
    x, y, th = pose[..., 0], pose[..., 1], pose[..., 2]
    chord = v * t * np.sinc(w * t / (2 * np.pi))
    mid = th + 0.5 * w * t
    return np.stack([x + chord * np.cos(mid), y + chord * np.sin(mid), wrap(th + w * t)], axis=-1)
