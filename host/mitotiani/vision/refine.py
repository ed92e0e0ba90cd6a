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


class MarkerRefiner:
    def __init__(self, mapping: PlaneMapping, dictionary: cv2.aruco.Dictionary,
                 marker_ids: np.ndarray):
        self.mapping = mapping
        K = mapping.intrinsics.K
        self._K, self._Kinv, self._dist = K, np.linalg.inv(K), mapping.intrinsics.dist
        cells = dictionary.markerSize + 2
        self.cells = cells
        # Expected cell colours (True = white), border included, rotation 0.
        self._bits = np.array([cv2.aruco.generateImageMarker(dictionary, int(i), cells) > 127
                               for i in marker_ids])
        f = np.linspace(0.2, 0.8, EDGE_POINTS)
        self._f = f
        self._s = np.arange(-PROFILE_HALF_PX, PROFILE_HALF_PX + 1e-9, PROFILE_STEP_PX)
        c = (np.arange(cells) + 0.5) / cells
        self._cell_uv = np.stack(np.meshgrid(c, c), axis=-1).reshape(-1, 2)  # (cells^2, 2) x, y

    def _distort(self, ideal: np.ndarray) -> np.ndarray:
        norm = np.c_[ideal, np.ones(len(ideal))] @ self._Kinv.T
        px, _ = cv2.projectPoints(norm, np.zeros(3), np.zeros(3), self._K, self._dist)
        return px.reshape(-1, 2)

    def refine(self, grey: np.ndarray, predicted: np.ndarray, which: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """predicted (m, 4, 2) distorted corners in ArUco order for the robots `which`
        (m,) -> (refined corners (m, 4, 2), ok (m,))."""
        m = len(predicted)
        if m == 0:
            return predicted, np.zeros(0, bool)
        a = predicted
        b = np.roll(predicted, -1, axis=1)                     # edge k runs corner k -> k+1
        centre = predicted.mean(axis=1, keepdims=True)
        d = b - a
        normal = np.stack([d[..., 1], -d[..., 0]], axis=-1)
        normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
        outward = np.sign(np.sum(normal * ((a + b) / 2 - centre), axis=-1, keepdims=True))
        normal *= outward                                       # (m, 4, 2)
        base = a[:, :, None, :] + self._f[None, None, :, None] * d[:, :, None, :]  # (m,4,E,2)
        prof = base[..., None, :] + self._s[:, None] * normal[:, :, None, None, :]  # (m,4,E,S,2)
        # cv2.remap quantizes positions to 1/32 px; over 16 points x 9 samples per edge that
        # averages out (measured: no change in accuracy), and it is ~5x cheaper here.
        flat = prof.reshape(1, -1, 2).astype(np.float32)
        vals = cv2.remap(grey, flat[..., 0], flat[..., 1], cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE).reshape(prof.shape[:-1]).astype(np.float32)
        grad = np.diff(vals, axis=-1)                           # dark (in) -> bright (out)
        k = np.argmax(grad, axis=-1)
        g_max = np.take_along_axis(grad, k[..., None], -1)[..., 0]
        km, kp = np.clip(k - 1, 0, grad.shape[-1] - 1), np.clip(k + 1, 0, grad.shape[-1] - 1)
        gm = np.take_along_axis(grad, km[..., None], -1)[..., 0]
        gp = np.take_along_axis(grad, kp[..., None], -1)[..., 0]
        denom = gm - 2 * g_max + gp
        offset = np.where(np.abs(denom) > 1e-6, 0.5 * (gm - gp) / np.where(denom == 0, 1, denom), 0.0)
        offset = np.clip(offset, -0.5, 0.5)
        # grad[k] sits between samples k and k+1.
        s_edge = self._s[0] + (k + 0.5 + offset) * PROFILE_STEP_PX
        strong = (g_max / PROFILE_STEP_PX >= MIN_STEP_GREY) & (k > 0) & (k < grad.shape[-1] - 1)
        pts = base + s_edge[..., None] * normal[:, :, None, :]  # (m, 4, E, 2) distorted
        ideal = self.mapping.undistort_fast(pts.reshape(-1, 2)).reshape(pts.shape)
        # Total least squares line per edge, weights 0 for weak points.
        w = strong.astype(np.float64)
        wsum = np.maximum(w.sum(axis=-1), 1e-9)
        mean = (ideal * w[..., None]).sum(axis=2) / wsum[..., None]
        q = (ideal - mean[:, :, None, :]) * np.sqrt(w)[..., None]
        sxx, syy = (q[..., 0] ** 2).sum(-1), (q[..., 1] ** 2).sum(-1)
        sxy = (q[..., 0] * q[..., 1]).sum(-1)
        angle = 0.5 * np.arctan2(2 * sxy, sxx - syy)           # direction of the line
        dirs = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        lines = np.concatenate([np.stack([-dirs[..., 1], dirs[..., 0]], -1),
                                -(np.stack([-dirs[..., 1], dirs[..., 0]], -1) * mean).sum(-1, keepdims=True)], -1)
        # Corner k is where edge k-1 (into it) meets edge k (out of it).
        l1, l2 = np.roll(lines, 1, axis=1), lines  # (explicit cross: np.cross is slow here)
        hx = l1[..., 1] * l2[..., 2] - l1[..., 2] * l2[..., 1]
        hy = l1[..., 2] * l2[..., 0] - l1[..., 0] * l2[..., 2]
        hw = l1[..., 0] * l2[..., 1] - l1[..., 1] * l2[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):  # parallel lines: refused below
            corners_ideal = np.stack([hx / hw, hy / hw], axis=-1)
        finite = np.isfinite(corners_ideal).all(axis=(1, 2))
        corners_ideal[~finite] = predicted[~finite]
        corners = self._distort(corners_ideal.reshape(-1, 2)).reshape(m, 4, 2)
        ok = finite & (strong.sum(axis=-1) >= EDGE_POINTS - 2).all(axis=1)
        ok &= np.abs(corners - predicted).max(axis=(1, 2)) < PROFILE_HALF_PX + 1.0
        ok &= self._bits_match(grey, corners_ideal, which)
        return corners, ok

    def _bits_match(self, grey: np.ndarray, corners_ideal: np.ndarray, which: np.ndarray) -> np.ndarray:
        """Read every cell at its centre (bilinear in the corners: a 25 px marker is
        affine to well under a cell) and compare with the id's cells."""
        m = len(corners_ideal)
        u, v = self._cell_uv[:, 0], self._cell_uv[:, 1]
        wts = np.stack([(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v], axis=-1)  # (C, 4)
        centres = np.einsum("ck,mkd->mcd", wts, corners_ideal)
        px = self._distort(centres.reshape(-1, 2)).astype(np.float32).reshape(1, -1, 2)
        vals = cv2.remap(grey, px[..., 0], px[..., 1], cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE).astype(np.float32).reshape(m, -1)
        white = self._bits[which].reshape(m, -1)
        hi = (vals * white).sum(1) / np.maximum(white.sum(1), 1)
        lo = (vals * ~white).sum(1) / np.maximum((~white).sum(1), 1)
        bad = ((vals > ((lo + hi) / 2)[:, None]) != white).sum(axis=1)
        return (hi - lo >= 2 * MIN_STEP_GREY) & (bad <= MAX_BAD_BITS)
