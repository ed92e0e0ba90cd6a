"""The simulated overhead camera: a pinhole with OpenCV's (k1, k2, p1, p2, k3) distortion,
placed above the workspace. It is the ground truth the vision tests compare against, so it
projects with cv2.projectPoints: exactly the model the calibration estimates."""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any
from collections.abc import Mapping

import cv2
import numpy as np

# Default rig: 1280x720 camera ~2.5 m above the centre of the 4.13 m x 2.32 m workspace,
# a wide lens with mild barrel distortion and a slightly imperfect mounting.
DEFAULTS: dict[str, Any] = {
    "width": 1280,
    "height": 720,
    "fx": 740.0,
    "fy": 740.0,
    "cx": 643.5,
    "cy": 358.0,
    "dist": [-0.11, 0.035, 0.0006, -0.0004, -0.004],
    "position_m": [0.012, -0.018, 2.5],
    # Tilt of the optical axis from straight down, and the rotation about it (rad).
    "roll_rad": 0.012,
    "pitch_rad": -0.015,
    "yaw_rad": 0.006,
}


@dataclass(frozen=True)
class PlaneProjector:
    """xy (n, 2) -> centre + (xy - centre) * factor: where a localizer that puts every
    point on one plane sees points at other heights (CameraModel.plane_projector); its
    constants are read by the fast camera's compiled loop (camera/fast.py)."""

    centre: np.ndarray          # (2,) the camera centre's xy
    factor: np.ndarray          # (n,) per point

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        return self.centre + (np.asarray(xy) - self.centre) * self.factor[:, None]


class CameraConfigError(ValueError):
    """A camera configuration key is missing or invalid."""


def _rotation_looking_down(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """World->camera rotation: image x along world x, image y along world -y, optical
    axis along world -z, then small rotations about the camera axes."""
    base = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    rx = cv2.Rodrigues(np.array([pitch, 0.0, 0.0]))[0]
    ry = cv2.Rodrigues(np.array([0.0, roll, 0.0]))[0]
    rz = cv2.Rodrigues(np.array([0.0, 0.0, yaw]))[0]
    return rz @ ry @ rx @ base


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics K (3x3), distortion (5,), size, and world->camera pose (R, t):
    X_cam = R X_world + t."""

    K: np.ndarray
    dist: np.ndarray
    width: int
    height: int
    R: np.ndarray
    t: np.ndarray
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | None = None) -> CameraModel:
        """Build from a mapping (e.g. a TOML table); missing keys take DEFAULTS."""
        cfg = dict(DEFAULTS)
        given = dict(config or {})
        for key in given:
            if key not in DEFAULTS:
                raise CameraConfigError(f"camera.{key}: unknown key (known: {sorted(DEFAULTS)})")
        # Another resolution of the same lens: scale the default intrinsics with the width.
        scale = float(given.get("width", DEFAULTS["width"])) / DEFAULTS["width"]
        for key in ("fx", "fy"):
            cfg[key] = DEFAULTS[key] * scale
        cfg["cx"] = (float(given.get("width", DEFAULTS["width"])) - 1) / 2 + 4.0 * scale
        cfg["cy"] = (float(given.get("height", DEFAULTS["height"])) - 1) / 2 - 1.5 * scale
        cfg.update(given)
        try:
            width, height = int(cfg["width"]), int(cfg["height"])
            fx, fy, cx, cy = (float(cfg[k]) for k in ("fx", "fy", "cx", "cy"))
            dist = np.asarray(cfg["dist"], dtype=np.float64).reshape(-1)
            position = np.asarray(cfg["position_m"], dtype=np.float64).reshape(3)
            angles = [float(cfg[k]) for k in ("roll_rad", "pitch_rad", "yaw_rad")]
        except (TypeError, ValueError) as exc:
            raise CameraConfigError(f"camera: invalid value ({exc})") from exc
        if width <= 0 or height <= 0 or fx <= 0 or fy <= 0:
            raise CameraConfigError("camera: width, height, fx and fy must be > 0")
        if dist.size != 5:
            raise CameraConfigError(f"camera.dist: need 5 values (k1, k2, p1, p2, k3), got {dist.size}")
        if position[2] <= 0:
            raise CameraConfigError("camera.position_m: the camera must be above the floor (z > 0)")
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        R = _rotation_looking_down(*angles)
        return cls(K=K, dist=dist, width=width, height=height, R=R, t=-R @ position)

    @property
    def size(self) -> tuple[int, int]:
        return (self.width, self.height)

    @property
    def rvec(self) -> np.ndarray:
        return self._rvec().copy()

    def _rvec(self) -> np.ndarray:
        """R as a Rodrigues vector, converted once: every projection needs it, several
        per rendered frame. Read only."""
        rvec = self._cache.get("rvec")
        if rvec is None:
            rvec = self._cache["rvec"] = cv2.Rodrigues(self.R)[0].reshape(3)
            rvec.flags.writeable = False
        return rvec

    @property
    def position(self) -> np.ndarray:
        return -self.R.T @ self.t

    def seen_on_plane(self, xy: np.ndarray, true_z: np.ndarray, plane_z: float) -> np.ndarray:
        """Where a localizer that puts every point on the plane z = plane_z sees points xy
        (n, 2) that really are at heights true_z (n,): where the ray from the camera centre
        through each meets that plane (exact for a pinhole camera, whatever its tilt;
        the lens moves both alike)."""
        return self.plane_projector(true_z, plane_z)(xy)

    def plane_projector(self, true_z: np.ndarray, plane_z: float) -> PlaneProjector:
        """seen_on_plane for fixed heights, its constants worked out once (the fast camera
        asks every frame)."""
        c = self.position
        f = (c[2] - plane_z) / (c[2] - np.asarray(true_z, dtype=np.float64))
        return PlaneProjector(c[:2].copy(), f)

    def project(self, points_world: np.ndarray) -> np.ndarray:
        """World points (n, 3) -> distorted pixel coordinates (n, 2)."""
        pts = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
        if len(pts) == 0:
            return np.zeros((0, 2))
        px, _ = cv2.projectPoints(pts, self._rvec(), self.t, self.K, self.dist)
        return px.reshape(-1, 2)

    def ideal_from_pixel_map(self) -> np.ndarray:
        """(H, W, 2) float32: for every distorted pixel centre, where it would be in an
        ideal (distortion-free) pinhole image with the same K. Computed once: the
        renderer warps textures into the ideal image and reads them through this map."""
        if "ideal" not in self._cache:
            self._cache["ideal"] = _ideal_map(np.asarray(self.K, np.float64).tobytes(),
                                              np.asarray(self.dist, np.float64).tobytes(),
                                              self.width, self.height)
        return self._cache["ideal"]


@functools.lru_cache(maxsize=4)
def _ideal_map(K: bytes, dist: bytes, width: int, height: int) -> np.ndarray:
    """The lens map of one camera, shared by every model of it in this process (it takes
    ~0.3 s, and a suite of runs builds a renderer per run); read only."""
    K_, dist_ = np.frombuffer(K).reshape(3, 3), np.frombuffer(dist)
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    pix = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-9)
    ideal = cv2.undistortPoints(pix, K_, dist_, P=K_, criteria=crit)
    out = ideal.reshape(height, width, 2).astype(np.float32)
    out.flags.writeable = False
    return out
