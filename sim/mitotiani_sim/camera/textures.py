"""Textures the renderer warps into the image: each robot's top plate (dark body disc, white
card, ArUco marker) and the floor. Texture images carry premultiplied grey and alpha so that
area-averaged samples composite correctly at the plate's edges."""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .model import CameraModel

TEXELS_PER_CELL = 10  # texture resolution: several texels per rendered sub-sample
BODY_GREY = 60.0
SIDE_GREY = 35.0
CARD_GREY = 235.0
INK_GREY = 25.0


@dataclass(frozen=True)
class PlateGeometry:
    """The robot's top face at height_m: a disc of body_radius_m with a white card
    (marker_size_m + 2 margin_m) in its centre; the marker's x axis is the robot's heading."""

    marker_size_m: float
    margin_m: float
    body_radius_m: float
    height_m: float

    def half_extent_m(self) -> float:
        return max(self.body_radius_m, self.marker_size_m / 2 + self.margin_m)


def marker_image(dictionary: cv2.aruco.Dictionary, marker_id: int, cells: int) -> np.ndarray:
    """The marker's black/white cells, one texel per cell (borderBits = 1)."""
    return cv2.aruco.generateImageMarker(dictionary, int(marker_id), cells, borderBits=1)


def plate_texture(dictionary: cv2.aruco.Dictionary, marker_id: int,
                  plate: PlateGeometry) -> tuple[np.ndarray, float]:
    """(T, T, 2) float32 [grey * alpha, alpha] texture of one robot's top, and its texel
    size in metres. Texel (i, j) covers plate coordinates around the texture centre."""
    cells = dictionary.markerSize + 2
    texel_m = plate.marker_size_m / (cells * TEXELS_PER_CELL)
    half = int(np.ceil(plate.half_extent_m() / texel_m)) + 2  # + a transparent rim
    size = 2 * half
    c = size / 2.0
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) + 0.5
    r = np.hypot(xx - c, yy - c) * texel_m
    alpha = np.clip(plate.body_radius_m / texel_m - r / texel_m + 0.5, 0, 1)  # AA disc edge
    grey = np.full((size, size), BODY_GREY, np.float32)
    card = int(round((plate.marker_size_m / 2 + plate.margin_m) / texel_m))
    grey[half - card:half + card, half - card:half + card] = CARD_GREY
    alpha[half - card:half + card, half - card:half + card] = 1.0
    cells_img = marker_image(dictionary, marker_id, cells)
    marker = cv2.resize(cells_img, None, fx=TEXELS_PER_CELL, fy=TEXELS_PER_CELL,
                        interpolation=cv2.INTER_NEAREST).astype(np.float32)
    m = marker.shape[0] // 2
    grey[half - m:half + m, half - m:half + m] = INK_GREY + marker * ((CARD_GREY - INK_GREY) / 255.0)
    return np.dstack([grey * alpha, alpha]).astype(np.float32), texel_m


def box_prefilter(texture: np.ndarray, width_texels: float) -> np.ndarray:
    """The texture averaged over a centred box ``width_texels`` wide along each axis (the
    end taps weigh their fraction), transparent beyond its edges. Sampled once where a
    sample stands for that many texels, it gives the area average that many sub-samples
    would: the box's spectrum vanishes at the sample rate and its harmonics, so summed
    coverage stays exact; bilinear sampling adds only its one-texel tent."""
    half = max(float(width_texels), 1.0) / 2.0
    r = int(np.ceil(half - 0.5))
    k = np.arange(-r, r + 1, dtype=np.float64)
    kernel = np.minimum(k + 0.5, half) - np.maximum(k - 0.5, -half)
    kernel = (kernel / kernel.sum()).astype(np.float32)
    return cv2.sepFilter2D(np.asarray(texture, np.float32), -1, kernel, kernel,
                           borderType=cv2.BORDER_CONSTANT)


def floor_radiance(camera: CameraModel, rng: np.random.Generator,
                   tile_m: float = 0.6, level: float = 190.0) -> np.ndarray:
    """A light grey floor with low-frequency mottling, fine grain, and tile joints drawn
    through the true projection (so they bend with the lens distortion). (H, W) float32."""
    w, h = camera.width, camera.height
    coarse = rng.standard_normal((h // 40 + 2, w // 40 + 2)).astype(np.float32)
    mottle = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC) * 6.0
    grain = cv2.GaussianBlur(rng.standard_normal((h, w)).astype(np.float32), (0, 0), 1.2) * 4.0
    img = (level + mottle + grain).astype(np.float32)
    joints = np.zeros((h, w), np.uint8)
    # Stay within the field of view: the distortion polynomial folds back far outside it.
    xs, ys = np.linspace(-2.4, 2.4, 400), np.linspace(-1.4, 1.4, 400)
    for k in np.arange(-2.4, 2.4 + 1e-9, tile_m):
        lines = [np.c_[np.full_like(ys, k), ys, np.zeros_like(ys)]]
        if abs(k) <= 1.4:
            lines.append(np.c_[xs, np.full_like(xs, k), np.zeros_like(xs)])
        for pts in lines:
            px = camera.project(pts)
            cv2.polylines(joints, [np.round(px * 16).astype(np.int32)], False, 255, 2,
                          cv2.LINE_AA, shift=4)
    return img - joints.astype(np.float32) * (35.0 / 255.0)
