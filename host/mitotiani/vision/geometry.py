"""The calibrated camera: intrinsics and pose, stored as OpenCV FileStorage YAML, and the
exact mapping between pixels and any horizontal plane z = h (rays through the lens model
intersected with the plane: no parallax error for markers above the floor)."""
from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .errors import VisionError

_UNDISTORT = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-10)


@functools.lru_cache(maxsize=4)
def _ideal_map(K: bytes, dist: bytes, width: int, height: int) -> np.ndarray:
    """Distorted pixel -> ideal pixel map of one calibration, (h, w, 2) float32, shared by
    every mapping of it in this process (it takes ~0.3 s; a suite builds one per run)."""
    K_, dist_ = np.frombuffer(K).reshape(3, 3), np.frombuffer(dist)
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    grid = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    ideal = cv2.undistortPoints(grid, K_, dist_, P=K_, criteria=_UNDISTORT)
    out = ideal.reshape(height, width, 2).astype(np.float32)
    out.flags.writeable = False
    return out


_PARSE_DETAIL = re.compile(r"\((\d+)\): (.*?)'?\s*$", re.S)


def _parse_detail(exc: BaseException) -> str:
    """The line and reason of an OpenCV FileStorage parse error, without OpenCV's source
    location (a bad file surfaces as a SystemError whose cause is the cv2.error)."""
    inner = exc.__cause__ or exc.__context__ or exc
    text = str(inner).strip()
    match = _PARSE_DETAIL.search(text.split("in function", 1)[-1])
    # Anything but a parse error (an assertion on a binary file) says nothing to a user.
    return f"line {match.group(1)}: {match.group(2).strip()}" \
        if match and "Parsing error" in text else ""


_FORMAT_HINT = ("an OpenCV FileStorage YAML file starts with '%YAML:1.0' and holds named "
                "entries such as camera_matrix: !!opencv-matrix")


def _open_storage(path: str | Path, what: str) -> cv2.FileStorage:
    path = Path(path)
    if not path.is_file():
        raise VisionError(f"{what} file {path} does not exist")
    if path.stat().st_size == 0:
        raise VisionError(f"{what} file {path} is empty; {_FORMAT_HINT}")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as exc:  # a parse error surfaces as either
        detail = _parse_detail(exc)
        raise VisionError(f"{what} file {path} is not OpenCV FileStorage YAML"
                          f"{f' ({detail})' if detail else ''}; {_FORMAT_HINT}") from None
    if not fs.isOpened() or fs.root().empty() or not fs.root().isMap():
        raise VisionError(f"{what} file {path} is empty or not OpenCV FileStorage YAML; "
                          f"{_FORMAT_HINT}")
    return fs


def _keys(fs: cv2.FileStorage) -> str:
    try:
        keys = fs.root().keys()
    except UnicodeDecodeError:      # names that are not UTF-8: not a calibration anyway
        return "entries whose names are not text"
    return ", ".join(keys) if keys else "nothing"


def _is_matrix_node(node: cv2.FileNode) -> bool:
    """An !!opencv-matrix with integer rows and cols, a dt string and rows x cols data.
    Checked before FileNode.mat(): OpenCV 5.1 aborts the process (a double free) on a
    matrix whose 'cols' is missing."""
    if not node.isMap():
        return False
    rows, cols, dt, data = (node.getNode(k) for k in ("rows", "cols", "dt", "data"))
    if not (rows.isInt() and cols.isInt() and dt.isString() and data.isSeq()):
        return False
    return 0 < int(rows.real()) * int(cols.real()) == data.size()


def _read_mat(fs: cv2.FileStorage, key: str, path: str | Path, shape: tuple[int, ...],
              redo: str = "") -> np.ndarray:
    """A finite matrix of `shape` (size checked, then reshaped) named `key`."""
    node = fs.getNode(key)
    want = "x".join(map(str, shape))
    if node.empty():
        raise VisionError(f"{path}: '{key}' ({want} matrix) is missing; the file holds "
                          f"{_keys(fs)}{redo}")
    try:
        mat = node.mat() if _is_matrix_node(node) else None
    except cv2.error:
        mat = None
    if mat is None or mat.size != int(np.prod(shape)):
        got = "a string" if node.isString() else (
            f"{mat.size} numbers" if mat is not None else "not an !!opencv-matrix")
        raise VisionError(f"{path}: '{key}' must be a {want} !!opencv-matrix, got {got}{redo}")
    mat = np.asarray(mat, np.float64).reshape(shape)
    if not np.all(np.isfinite(mat)):
        raise VisionError(f"{path}: '{key}' holds NaN or infinity{redo}")
    return mat


def _read_size(fs: cv2.FileStorage, key: str, path: str | Path, redo: str) -> int:
    node = fs.getNode(key)
    if node.empty() or not node.isInt() or int(node.real()) <= 0:
        raise VisionError(f"{path}: '{key}' (a positive integer, pixels) is missing or invalid; "
                          f"the file holds {_keys(fs)}{redo}")
    return int(node.real())


def _read_real(fs: cv2.FileStorage, key: str) -> float:
    node = fs.getNode(key)  # read before release(): nodes die with their storage
    return float("nan") if node.empty() else float(node.real())


@dataclass(frozen=True)
class Intrinsics:
    """Camera matrix K, distortion (k1, k2, p1, p2, k3) and the image size they hold for."""

    K: np.ndarray
    dist: np.ndarray
    width: int
    height: int
    rms_px: float = float("nan")

    def save(self, path: str | Path) -> None:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
        fs.write("image_width", int(self.width))
        fs.write("image_height", int(self.height))
        fs.write("camera_matrix", np.asarray(self.K, np.float64))
        fs.write("distortion_coefficients", np.asarray(self.dist, np.float64).reshape(1, -1))
        fs.write("rms_px", float(self.rms_px))
        fs.release()

    @classmethod
    def load(cls, path: str | Path) -> Intrinsics:
        redo = " (write it with `mitotiani calibrate camera`)"
        fs = _open_storage(path, "camera intrinsics")
        try:
            K = _read_mat(fs, "camera_matrix", path, (3, 3), redo)
            dist = _read_mat(fs, "distortion_coefficients", path, (5,), redo)
            width = _read_size(fs, "image_width", path, redo)
            height = _read_size(fs, "image_height", path, redo)
            rms = _read_real(fs, "rms_px")
        finally:
            fs.release()
        if not (K[0, 0] > 0 and K[1, 1] > 0 and K[2, 2] == 1):
            raise VisionError(f"{path}: 'camera_matrix' is not a camera matrix (needs fx > 0, "
                              f"fy > 0 and a last row 0 0 1), got {K.tolist()}{redo}")
        return cls(K, dist, width, height, rms)


@dataclass(frozen=True)
class CameraPose:
    """World -> camera: X_cam = R(rvec) X_world + tvec (world: workspace centre, z up)."""

    rvec: np.ndarray
    tvec: np.ndarray
    rms_px: float = float("nan")

    @property
    def R(self) -> np.ndarray:
        return cv2.Rodrigues(np.asarray(self.rvec, np.float64).reshape(3))[0]

    @property
    def position(self) -> np.ndarray:
        return -self.R.T @ np.asarray(self.tvec, np.float64).reshape(3)

    def save(self, path: str | Path) -> None:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
        fs.write("rvec", np.asarray(self.rvec, np.float64).reshape(3, 1))
        fs.write("tvec", np.asarray(self.tvec, np.float64).reshape(3, 1))
        fs.write("rms_px", float(self.rms_px))
        fs.release()

    @classmethod
    def load(cls, path: str | Path) -> CameraPose:
        redo = " (write it with `mitotiani calibrate floor`)"
        fs = _open_storage(path, "floor calibration")
        try:
            rvec = _read_mat(fs, "rvec", path, (3,), redo)
            tvec = _read_mat(fs, "tvec", path, (3,), redo)
            rms = _read_real(fs, "rms_px")
        finally:
            fs.release()
        return cls(rvec, tvec, rms)


class PlaneMapping:
    """Pixels <-> points on horizontal planes, for a calibrated camera."""

    def __init__(self, intrinsics: Intrinsics, pose: CameraPose):
        self.intrinsics, self.pose = intrinsics, pose
        self._R = pose.R
        self._C = pose.position

    def project(self, points_world: np.ndarray) -> np.ndarray:
        """World points (n, 3) -> distorted pixels (n, 2)."""
        pts = np.asarray(points_world, np.float64).reshape(-1, 3)
        if len(pts) == 0:
            return np.zeros((0, 2))
        px, _ = cv2.projectPoints(pts, np.asarray(self.pose.rvec, np.float64).reshape(3),
                                  np.asarray(self.pose.tvec, np.float64).reshape(3),
                                  self.intrinsics.K, self.intrinsics.dist)
        return px.reshape(-1, 2)

    def undistort_fast(self, pixels: np.ndarray) -> np.ndarray:
        """Distorted pixels (n, 2) -> ideal pixels (same K), by bilinear lookup (cv2.remap)
        in a map computed once (~0.3 s). remap quantizes positions to 1/32 px, so single
        points are off by up to ~0.02 px, without bias; for many points (edge fits) that
        averages out, and it costs a few microseconds instead of an iteration per point."""
        if not hasattr(self, "_ideal_map"):
            intr = self.intrinsics
            self._ideal_map = _ideal_map(np.asarray(intr.K, np.float64).tobytes(),
                                         np.asarray(intr.dist, np.float64).tobytes(),
                                         int(intr.width), int(intr.height))
        px = np.asarray(pixels, np.float32).reshape(1, -1, 2)
        out = cv2.remap(self._ideal_map, px[..., 0], px[..., 1], cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_REPLICATE)
        return out.reshape(-1, 2).astype(np.float64)

    def to_plane(self, pixels: np.ndarray, z: float | np.ndarray) -> np.ndarray:
        """Distorted pixels (n, 2) -> world (x, y) (n, 2) on the plane(s) z."""
        px = np.asarray(pixels, np.float64).reshape(-1, 1, 2)
        if len(px) == 0:
            return np.zeros((0, 2))
        normal = cv2.undistortPoints(px, self.intrinsics.K, self.intrinsics.dist,
                                     criteria=_UNDISTORT).reshape(-1, 2)
        rays = normal @ self._R[:2] + self._R[2]  # [x, y, 1] R = (R^T d^T)^T
        s = (np.asarray(z, np.float64) - self._C[2]) / rays[:, 2]
        return self._C[:2] + s[:, None] * rays[:, :2]
