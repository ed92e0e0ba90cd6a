"""Track a known marker from its predicted corners without re-detecting it: sub-pixel
edge points across each of the four outer edges, straight lines fitted to them in the
undistorted image, corners from the lines' intersections, then the marker's cells read
back and checked against its id. Vectorised over robots: a few numpy calls and one
cv2.remap for all of them, instead of ~0.1 ms of ArucoDetector work per marker.

Anything doubtful (weak edges, a wrong bit, a jump) is reported as failed, and the
caller falls back to detection in a region of interest."""
from __future__ import annotations

import cv2
import numpy as np

from .geometry import PlaneMapping

EDGE_POINTS = 16         # sample points along each edge, away from the corners
PROFILE_HALF_PX = 3.0    # search this far either side of the predicted edge...
PROFILE_STEP_PX = 0.75   # coarser than it looks: the parabolic peak fit is sub-sample, and
                         # on rendered frames 0.75 px beat 0.25-0.5 px (less noise-fitting)
MIN_STEP_GREY = 25.0     # ...for a dark -> bright step at least this strong
MAX_BAD_BITS = 1


NEXT = np.array([1, 2, 3, 0])   # edge k runs from corner k to corner NEXT[k]
PREV = np.array([3, 0, 1, 2])


class MarkerRefiner:
    def __init__(self, mapping: PlaneMapping, dictionary: cv2.aruco.Dictionary,
                 marker_ids: np.ndarray):
        self.mapping = mapping
        K = mapping.intrinsics.K
        self._K, self._Kinv, self._dist = K, np.linalg.inv(K), mapping.intrinsics.dist
        self._zero = np.zeros(3)
        cells = dictionary.markerSize + 2
        # Expected cell colours (True = white), border included, rotation 0.
        self._white = np.array([cv2.aruco.generateImageMarker(dictionary, int(i), cells) > 127
                                for i in marker_ids]).reshape(len(marker_ids), -1)
        self._f = np.linspace(0.2, 0.8, EDGE_POINTS)[None, None, :, None]
        self._s = np.arange(-PROFILE_HALF_PX, PROFILE_HALF_PX + 1e-9, PROFILE_STEP_PX)
        c = (np.arange(cells) + 0.5) / cells
        u, v = (g.ravel() for g in np.meshgrid(c, c))
        # Cell centres as bilinear weights of the 4 corners (a 25 px marker is affine to
        # well under a cell).
        self._cell_w = np.stack([(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v], axis=-1)

    def _distort(self, ideal: np.ndarray) -> np.ndarray:
        norm = ideal @ self._Kinv[:, :2].T + self._Kinv[:, 2]   # K⁻¹ [u, v, 1]
        px, _ = cv2.projectPoints(norm, self._zero, self._zero, self._K, self._dist)
        return px.reshape(-1, 2)

    @staticmethod
    def _sample(grey: np.ndarray, pts: np.ndarray) -> np.ndarray:
        # cv2.remap quantizes positions to 1/32 px; over 16 points x 9 samples per edge
        # that averages out (measured: no change in accuracy) and it is cheap.
        flat = pts.reshape(1, -1, 2).astype(np.float32)
        out = cv2.remap(grey, flat[..., 0], flat[..., 1], cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_REPLICATE)
        return out.reshape(pts.shape[:-1]).astype(np.float32)

    def refine(self, grey: np.ndarray, predicted: np.ndarray, which: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """predicted (m, 4, 2) distorted corners in ArUco order for the robots `which`
        (m,) -> (refined corners (m, 4, 2), ok (m,))."""
        m = len(predicted)
        if m == 0:
            return predicted, np.zeros(0, bool)
        d = predicted[:, NEXT] - predicted
        # ArUco corners run clockwise in the image, so (dy, -dx) points out of the marker.
        normal = d[..., ::-1] * (1.0, -1.0)
        normal /= np.sqrt((normal ** 2).sum(-1))[..., None]
        base = predicted[:, :, None, :] + self._f * d[:, :, None, :]           # (m, 4, E, 2)
        prof = base[..., None, :] + self._s[:, None] * normal[:, :, None, None, :]
        profile = self._sample(grey, prof)
        grad = profile[..., 1:] - profile[..., :-1]           # dark (in) -> bright (out)
        flat = grad.reshape(-1, grad.shape[-1])
        k = flat.argmax(axis=-1)
        rows = np.arange(len(flat))
        last = flat.shape[1] - 1
        # (np.clip's Python wrapper costs more than the arithmetic on these few values)
        gm, g0, gp = (flat[rows, np.maximum(k - 1, 0)], flat[rows, k],
                      flat[rows, np.minimum(k + 1, last)])
        denom = gm - 2 * g0 + gp
        offset = np.minimum(np.maximum(0.5 * (gm - gp) / np.where(np.abs(denom) > 1e-6, denom, -1e30),
                                       -0.5), 0.5)
        # grad[k] sits between samples k and k + 1.
        s_edge = (self._s[0] + (k + 0.5 + offset) * PROFILE_STEP_PX).reshape(grad.shape[:-1])
        strong = ((g0 >= MIN_STEP_GREY * PROFILE_STEP_PX) & (k > 0) & (k < last)).reshape(s_edge.shape)
        pts = base + s_edge[..., None] * normal[:, :, None, :]                # distorted
        ideal = self.mapping.undistort_fast(pts.reshape(-1, 2)).reshape(pts.shape)
        # Weighted total least squares line per edge (weak points weigh nothing).
        w = strong.astype(np.float64)[..., None]
        mean = (ideal * w).sum(axis=2) / np.maximum(w.sum(axis=2), 1e-9)
        q = (ideal - mean[:, :, None, :]) * w
        sxx, syy, sxy = (q[..., 0] ** 2).sum(-1), (q[..., 1] ** 2).sum(-1), (q[..., 0] * q[..., 1]).sum(-1)
        angle = 0.5 * np.arctan2(2 * sxy, sxx - syy)                          # line direction
        nx, ny = -np.sin(angle), np.cos(angle)
        c = -(nx * mean[..., 0] + ny * mean[..., 1])
        # Corner k is where edge PREV[k] (into it) meets edge k (out of it).
        ax, ay, ac = nx[:, PREV], ny[:, PREV], c[:, PREV]
        hw = ax * ny - ay * nx
        corners_ideal = np.empty(hw.shape + (2,))
        with np.errstate(divide="ignore", invalid="ignore"):                  # parallel: refused
            np.divide(ay * c - ac * ny, hw, out=corners_ideal[..., 0])
            np.divide(ac * nx - ax * c, hw, out=corners_ideal[..., 1])
        finite = np.isfinite(corners_ideal).all(axis=(1, 2))
        corners_ideal[~finite] = predicted[~finite]
        # Distort the corners and the cell centres in one call.
        centres = self._cell_w @ corners_ideal                                # (m, cells, 2)
        px = self._distort(np.concatenate([corners_ideal.reshape(-1, 2), centres.reshape(-1, 2)]))
        corners = px[:4 * m].reshape(m, 4, 2)
        ok = finite & (strong.sum(axis=-1) >= EDGE_POINTS - 2).all(axis=1)
        ok &= np.abs(corners - predicted).max(axis=(1, 2)) < PROFILE_HALF_PX + 1.0
        ok &= self._cells_match(self._sample(grey, px[4 * m:]).reshape(m, -1), self._white[which])
        return corners, ok

    @staticmethod
    def _cells_match(vals: np.ndarray, white: np.ndarray) -> np.ndarray:
        """The cells read at their centres against the id's cells: enough contrast and at
        most MAX_BAD_BITS wrong."""
        hi = (vals * white).sum(1) / np.maximum(white.sum(1), 1)
        lo = (vals * ~white).sum(1) / np.maximum((~white).sum(1), 1)
        bad = ((vals > ((lo + hi) / 2)[:, None]) != white).sum(axis=1)
        return (hi - lo >= 2 * MIN_STEP_GREY) & (bad <= MAX_BAD_BITS)
