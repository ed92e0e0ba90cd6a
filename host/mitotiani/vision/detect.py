"""ArUco detection tuned for small markers (25-35 px from an overhead camera), on full
frames or only inside regions of interest, and marker poses on the marker plane."""
from __future__ import annotations

import cv2
import numpy as np

from .errors import VisionError
from .geometry import PlaneMapping

MOSAIC_GAP = 8  # px between region-of-interest tiles
# Marker perimeter bounds in pixels (OpenCV takes them relative to the image size, which
# differs between the frame and the mosaic). Markers are 18-40 px a side here; the floor
# keeps the marker's own cells from becoming candidates, which can suppress the marker.
MIN_PERIMETER_PX = 40.0
MAX_PERIMETER_PX = 400.0


def dictionary_by_name(name: str) -> cv2.aruco.Dictionary:
    if not name.startswith("DICT_") or not hasattr(cv2.aruco, name):
        known = [n for n in dir(cv2.aruco) if n.startswith("DICT_")]
        raise VisionError(f"{name!r} is not an OpenCV ArUco dictionary (use one of {', '.join(known)})")
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def small_marker_parameters() -> cv2.aruco.DetectorParameters:
    p = cv2.aruco.DetectorParameters()
    # Two threshold windows sized for ~4 px cells instead of three (3, 13, 23).
    p.adaptiveThreshWinSizeMin = 5
    p.adaptiveThreshWinSizeMax = 15
    p.adaptiveThreshWinSizeStep = 10
    # Since 4.12 a marker whose white margin touches bright areas can be dropped.
    p.minMarkerDistanceRate = 0.05
    # Line fits on the whole contour beat corner-only SUBPIX on 4 px cells: on rendered
    # frames the centre error drops ~0.45 -> ~0.17 mm and the heading ~0.9 -> ~0.2 deg.
    p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_CONTOUR
    p.perspectiveRemovePixelPerCell = 6
    return p


class MarkerDetector:
    """Detect markers in the whole frame or in rectangles of it; corners (k, 4, 2) in
    full-frame pixel coordinates, ids (k,)."""

    def __init__(self, dictionary: str = "DICT_4X4_50",
                 parameters: cv2.aruco.DetectorParameters | None = None):
        self.dictionary = dictionary_by_name(dictionary)
        self._params = parameters or small_marker_parameters()
        self._fixed_rates = parameters is not None  # caller's parameters are used as given
        self._detector = cv2.aruco.ArucoDetector(self.dictionary, self._params)
        self._rate_for = 0

    @staticmethod
    def grey(image: np.ndarray) -> np.ndarray:
        if image.ndim == 3:
            return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        return image

    def _run(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        side = max(image.shape[:2])
        if not self._fixed_rates and side != self._rate_for:
            self._params.minMarkerPerimeterRate = MIN_PERIMETER_PX / side
            self._params.maxMarkerPerimeterRate = MAX_PERIMETER_PX / side
            self._detector.setDetectorParameters(self._params)
            self._rate_for = side
        corners, ids, _ = self._detector.detectMarkers(image)
        if ids is None or len(ids) == 0:
            return np.zeros((0, 4, 2)), np.zeros(0, int)
        return (np.asarray(corners, np.float64).reshape(-1, 4, 2),
                np.asarray(ids, int).reshape(-1))

    def detect(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._run(self.grey(image))

    def detect_in(self, image: np.ndarray, rois: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Search only the rectangles rois (m, 4) = x0, y0, x1, y1 (clipped to the frame).
        The crops are tiled into one mosaic and detected in ONE call: a call on a small
        image costs ~0.1 ms of fixed overhead, which would dominate with many robots.
        A marker seen by several overlapping rectangles is returned once."""
        grey = self.grey(image)
        h, w = grey.shape[:2]
        boxes = np.asarray(rois, int).reshape(-1, 4).copy()
        boxes[:, [0, 2]] = np.clip(boxes[:, [0, 2]], 0, w)
        boxes[:, [1, 3]] = np.clip(boxes[:, [1, 3]], 0, h)
        boxes = boxes[((boxes[:, 2] - boxes[:, 0]) >= 8) & ((boxes[:, 3] - boxes[:, 1]) >= 8)]
        m = len(boxes)
        if m == 0:
            return np.zeros((0, 4, 2)), np.zeros(0, int)
        cw, ch = int((boxes[:, 2] - boxes[:, 0]).max()), int((boxes[:, 3] - boxes[:, 1]).max())
        cols = int(np.ceil(np.sqrt(m)))
        rows = -(-m // cols)
        # Flat mid-grey gaps: no contour forms there, and no bright border touches a margin.
        mosaic = np.full((MOSAIC_GAP + rows * (ch + MOSAIC_GAP), MOSAIC_GAP + cols * (cw + MOSAIC_GAP)),
                         128, np.uint8)
        k = np.arange(m)
        ox = MOSAIC_GAP + (k % cols) * (cw + MOSAIC_GAP)
        oy = MOSAIC_GAP + (k // cols) * (ch + MOSAIC_GAP)
        for (x0, y0, x1, y1), tx, ty in zip(boxes, ox, oy):
            mosaic[ty:ty + y1 - y0, tx:tx + x1 - x0] = grey[y0:y1, x0:x1]
        corners, ids = self._run(mosaic)
        if len(ids) == 0:
            return corners, ids
        # Which tile each marker fell in; drop markers not wholly inside their tile.
        centre = corners.mean(axis=1)
        tile = (((centre[:, 1] - MOSAIC_GAP) // (ch + MOSAIC_GAP)) * cols
                + (centre[:, 0] - MOSAIC_GAP) // (cw + MOSAIC_GAP)).astype(int)
        tile = np.clip(tile, 0, m - 1)
        local = corners - np.stack([ox[tile], oy[tile]], axis=1)[:, None, :]
        size = (boxes[tile, 2:] - boxes[tile, :2])[:, None, :]
        inside = ((local >= 0) & (local <= size - 1)).all(axis=(1, 2))
        corners = (local + boxes[tile, None, :2])[inside]
        ids = ids[inside]
        _, first = np.unique(ids, return_index=True)
        first = np.sort(first)
        return corners[first], ids[first]


def marker_poses(corners: np.ndarray, mapping: PlaneMapping, height_m: float) -> np.ndarray:
    """(k, 4, 2) corners -> (k, 3) poses (x, y, theta) of the marker centres on the plane
    z = height_m; theta is the direction from the marker's left edge to its right edge
    (the robot's heading when the marker is mounted upright, top towards its left)."""
    k = len(corners)
    if k == 0:
        return np.zeros((0, 3))
    plane = mapping.to_plane(corners.reshape(-1, 2), height_m).reshape(k, 4, 2)
    centre = plane.mean(axis=1)  # a square's corner mean is its centre, in the plane
    c0, c1, c2, c3 = plane[:, 0], plane[:, 1], plane[:, 2], plane[:, 3]
    x_axis = (c1 - c0) + (c2 - c3)
    y_axis = (c0 - c3) + (c1 - c2)
    d = x_axis + y_axis[:, ::-1] * (1.0, -1.0)  # all four edges, rotated onto x
    pose = np.empty((k, 3))
    pose[:, :2] = centre
    pose[:, 2] = np.arctan2(d[:, 1], d[:, 0])
    return pose
