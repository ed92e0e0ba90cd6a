"""Camera calibration: intrinsics from views of a printed ChArUco board, and the camera's
pose over the floor from markers or points at known world positions (solvePnP over all
of them, so the mapping to any plane z = h is exact, unlike a floor-only homography)."""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Iterable, Sequence

import cv2
import numpy as np

from .detect import MarkerDetector, dictionary_by_name
from .errors import VisionError
from .geometry import CameraPose, Intrinsics


@dataclass(frozen=True)
class BoardSpec:
    """A ChArUco board: squares_x x squares_y chessboard squares, markers in the white ones."""

    squares_x: int = 7
    squares_y: int = 5
    square_m: float = 0.04
    marker_m: float = 0.03
    dictionary: str = "DICT_5X5_100"

    def __post_init__(self) -> None:
        if self.squares_x < 3 or self.squares_y < 3:
            raise VisionError("ChArUco board: need at least 3 x 3 squares")
        if not 0 < self.marker_m < self.square_m:
            raise VisionError(f"ChArUco board: marker side {self.marker_m} m must be > 0 and "
                              f"smaller than the square side {self.square_m} m")

    def board(self) -> cv2.aruco.CharucoBoard:
        return cv2.aruco.CharucoBoard((self.squares_x, self.squares_y), self.square_m,
                                      self.marker_m, dictionary_by_name(self.dictionary))

    def image(self, px_per_square: int = 100, margin_px: int = 0) -> np.ndarray:
        """A printable image of the board (print at 100 % scale; measure a square)."""
        size = (self.squares_x * px_per_square + 2 * margin_px,
                self.squares_y * px_per_square + 2 * margin_px)
        return self.board().generateImage(size, marginSize=margin_px, borderBits=1)


@dataclass(frozen=True)
class CharucoResult:
    intrinsics: Intrinsics
    views_used: int
    views_rejected: int


def calibrate_charuco(images: Iterable[np.ndarray], spec: BoardSpec = BoardSpec(),
                      min_corners: int = 8) -> CharucoResult:
    """Intrinsics (K, k1 k2 p1 p2 k3) from grey or BGR views of the board."""
    board = spec.board()
    detector = cv2.aruco.CharucoDetector(board)
    obj_pts, img_pts, size, rejected = [], [], None, 0
    for image in images:
        grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
        if size is None:
            size = grey.shape[::-1]
        elif grey.shape[::-1] != size:
            raise VisionError(f"calibration images differ in size: {size} and {grey.shape[::-1]}")
        corners, ids, _, _ = detector.detectBoard(grey)
        if ids is None or len(ids) < min_corners:
            rejected += 1
            continue
        obj, img = board.matchImagePoints(corners, ids)
        obj_pts.append(obj.astype(np.float32))
        img_pts.append(img.astype(np.float32))
    if size is None:
        raise VisionError("no calibration images given")
    if len(obj_pts) < 4:
        raise VisionError(f"only {len(obj_pts)} views show >= {min_corners} board corners "
                          f"({rejected} rejected): take 10-20 sharp views of the whole board, "
                          "tilted in different directions, and check the board parameters")
    rms, K, dist, _, _ = cv2.calibrateCamera(obj_pts, img_pts, size, None, None)
    intr = Intrinsics(K, dist.reshape(-1)[:5], int(size[0]), int(size[1]), float(rms))
    return CharucoResult(intr, len(obj_pts), rejected)


def calibrate_floor(intrinsics: Intrinsics, image_points: np.ndarray,
                    world_points: np.ndarray) -> CameraPose:
    """The camera's pose from >= 4 well-spread pixel <-> world correspondences."""
    img = np.asarray(image_points, np.float64).reshape(-1, 2)
    obj = np.asarray(world_points, np.float64).reshape(-1, 3)
    if len(img) != len(obj):
        raise VisionError(f"floor calibration: {len(img)} image points but {len(obj)} world points")
    if len(img) < 4:
        raise VisionError(f"floor calibration: need >= 4 points, got {len(img)}")
    spread = np.ptp(obj[:, :2], axis=0)
    if spread.min() < 1e-3:
        raise VisionError("floor calibration: the world points are (nearly) on a line; "
                          "spread them over the workspace")
    ok, rvec, tvec = cv2.solvePnP(obj, img, intrinsics.K, intrinsics.dist, flags=cv2.SOLVEPNP_SQPNP)
    if not ok:
        raise VisionError("floor calibration: solvePnP found no camera pose")
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, intrinsics.K, intrinsics.dist, rvec, tvec)
    proj, _ = cv2.projectPoints(obj, rvec, tvec, intrinsics.K, intrinsics.dist)
    rms = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img) ** 2, axis=1))))
    return CameraPose(rvec.reshape(3), tvec.reshape(3), rms)


@dataclass(frozen=True)
class FloorMarker:
    """A marker lying at a known place: centre (x, y, z), rotation theta (the direction of
    its top-left -> top-right edge), side length."""

    marker_id: int
    x: float
    y: float
    theta_rad: float
    size_m: float
    z: float = 0.0

    def corners(self) -> np.ndarray:
        h = self.size_m / 2
        local = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])
        c, s = np.cos(self.theta_rad), np.sin(self.theta_rad)
        xy = local @ np.array([[c, s], [-s, c]]) + [self.x, self.y]
        return np.c_[xy, np.full(4, self.z)]


@dataclass(frozen=True)
class FloorPoints:
    """The contents of a points.toml: known markers and/or explicit pixel <-> world pairs."""

    dictionary: str
    markers: tuple[FloorMarker, ...]
    pixels: np.ndarray   # (k, 2)
    world: np.ndarray    # (k, 3)


def load_floor_points(path: str | Path) -> FloorPoints:
    path = Path(path)
    if not path.is_file():
        raise VisionError(f"points file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise VisionError(f"{path}: not valid TOML: {exc}") from exc
    dictionary = data.get("dictionary", "DICT_4X4_50")
    dictionary_by_name(dictionary)
    default_size = data.get("marker_size_m")
    markers, seen = [], set()
    for k, m in enumerate(data.get("marker", [])):
        where = f"{path}: marker[{k}]"
        try:
            size = float(m.get("size_m", default_size))
            fm = FloorMarker(int(m["id"]), float(m["x"]), float(m["y"]),
                             np.radians(float(m.get("theta_deg", 0.0))), size, float(m.get("z", 0.0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise VisionError(f"{where}: needs id, x, y (m), optional theta_deg, z, size_m "
                              f"(or a top-level marker_size_m): {exc!r}") from exc
        if fm.marker_id in seen:
            raise VisionError(f"{where}: marker id {fm.marker_id} listed twice")
        if not fm.size_m > 0:
            raise VisionError(f"{where}: size_m must be > 0")
        seen.add(fm.marker_id)
        markers.append(fm)
    pix, world = [], []
    for k, p in enumerate(data.get("point", [])):
        try:
            pix.append([float(p["u"]), float(p["v"])])
            world.append([float(p["x"]), float(p["y"]), float(p.get("z", 0.0))])
        except (KeyError, TypeError, ValueError) as exc:
            raise VisionError(f"{path}: point[{k}] needs u, v (pixels) and x, y, optional z (m)") from exc
    if not markers and not pix:
        raise VisionError(f"{path}: no [[marker]] or [[point]] entries")
    return FloorPoints(dictionary, tuple(markers), np.array(pix, float).reshape(-1, 2),
                       np.array(world, float).reshape(-1, 3))


def floor_correspondences(image: np.ndarray, points: FloorPoints) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Pixel and world points from the markers found in image plus the explicit pairs;
    also the ids of listed markers that were not found."""
    # Floor markers are big (>= 10 cm, 40+ px): corner-based SUBPIX is unbiased there, while
    # the contour fit (best for the robots' small markers) puts corners ~0.5 px outward;
    # only the robots' centres and headings are immune to that.
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.minMarkerDistanceRate = 0.05
    corners, ids = MarkerDetector(points.dictionary, params).detect(image)
    found = {int(i): c for i, c in zip(ids, corners)}
    pix, world, missing = [points.pixels], [points.world], []
    for m in points.markers:
        if m.marker_id in found:
            pix.append(found[m.marker_id])
            world.append(m.corners())
        else:
            missing.append(m.marker_id)
    return np.concatenate(pix), np.concatenate(world), missing


def intrinsics_for(size: Sequence[int], intrinsics: Intrinsics) -> Intrinsics:
    """Refuse an image whose size is not the calibrated one (K would be wrong)."""
    if tuple(size) != (intrinsics.width, intrinsics.height):
        raise VisionError(f"image is {size[0]}x{size[1]} but the camera was calibrated at "
                          f"{intrinsics.width}x{intrinsics.height}; use the same resolution")
    return intrinsics
