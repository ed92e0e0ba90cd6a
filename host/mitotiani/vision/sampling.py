"""Bilinear sampling at float positions in numpy: cv2.remap quantizes positions to 1/32
pixel, which is 0.02 px of error where sub-pixel edges and lens maps need better."""
from __future__ import annotations

import numpy as np


def bilinear(image: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """image (H, W) or (H, W, C) sampled at (x, y) (any equal shapes), edges clamped;
    float64 result of shape x.shape (+ (C,))."""
    h, w = image.shape[:2]
    x = np.clip(np.asarray(x, np.float64), 0, w - 1)
    y = np.clip(np.asarray(y, np.float64), 0, h - 1)
    x0 = np.minimum(x.astype(np.intp), w - 2)
    y0 = np.minimum(y.astype(np.intp), h - 2)
    fx, fy = x - x0, y - y0
    if image.ndim == 3:
        fx, fy = fx[..., None], fy[..., None]
    top = image[y0, x0] * (1 - fx) + image[y0, x0 + 1] * fx
    bottom = image[y0 + 1, x0] * (1 - fx) + image[y0 + 1, x0 + 1] * fx
    return top * (1 - fy) + bottom * fy
