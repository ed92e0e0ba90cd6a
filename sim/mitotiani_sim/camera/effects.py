"""Image degradations of a cheap USB camera: vignetting and exposure, optics blur, slight
motion blur, sensor noise, JPEG compression. Applied to any 8-pixel-aligned region, so the
renderer can degrade only the regions that change from frame to frame."""
from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence

import cv2
import numpy as np

JPEG_BLOCK = 8


@dataclass(frozen=True)
class Effects:
    blur_sigma_px: float = 0.7        # optics + demosaicing softness
    motion_blur_px: float = 0.0       # length of a linear motion-blur kernel
    motion_blur_angle_rad: float = 0.0
    noise_sigma: float = 2.0          # grey levels, additive Gaussian
    exposure_gain: float = 1.0        # scene radiance -> grey levels multiplier
    vignetting: float = 0.25          # relative brightness loss at the image corners
    jpeg_quality: int | None = 80     # None: no compression

    def __post_init__(self) -> None:
        if self.blur_sigma_px < 0 or self.motion_blur_px < 0 or self.noise_sigma < 0:
            raise ValueError("Effects: blur, motion blur and noise must be >= 0")
        if not 0 <= self.vignetting < 1:
            raise ValueError("Effects.vignetting: must be in [0, 1)")
        if self.jpeg_quality is not None and not 1 <= self.jpeg_quality <= 100:
            raise ValueError("Effects.jpeg_quality: must be in 1..100 or None")

    @property
    def margin_px(self) -> int:
        """How far a change spreads through the blur kernels."""
        return int(np.ceil(3.0 * self.blur_sigma_px + self.motion_blur_px / 2.0)) + 1

    def gain_map(self, width: int, height: int) -> np.ndarray:
        """Exposure times a cos^4-like vignetting falloff, (H, W) float32."""
        u = (np.arange(width, dtype=np.float32) - (width - 1) / 2) / (width / 2)
        v = (np.arange(height, dtype=np.float32) - (height - 1) / 2) / (width / 2)
        r2 = u[None, :] ** 2 + v[:, None] ** 2
        r2_corner = 1.0 + (height / width) ** 2
        return (self.exposure_gain * (1.0 - self.vignetting * r2 / r2_corner)).astype(np.float32)

    def _motion_kernel(self) -> np.ndarray | None:
        if self.motion_blur_px < 0.5:
            return None
        size = int(np.ceil(self.motion_blur_px)) | 1
        kernel = np.zeros((size, size), np.float32)
        c = size // 2
        d = np.array([np.cos(self.motion_blur_angle_rad), -np.sin(self.motion_blur_angle_rad)])
        for s in np.linspace(-self.motion_blur_px / 2, self.motion_blur_px / 2, 4 * size):
            x, y = np.rint(c + s * d).astype(int)
            kernel[y, x] += 1.0
        return kernel / kernel.sum()

    def apply(self, radiance: np.ndarray, gain: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """float32 radiance region (grey levels) -> degraded uint8 region."""
        return self.apply_many([radiance], [gain], rng)[0]

    def apply_many(self, radiances: Sequence[np.ndarray], gains: Sequence[np.ndarray],
                   rng: np.random.Generator) -> list[np.ndarray]:
        """Degrade regions of one frame, as ``apply`` would one after another (the same
        noise draws, the same pixels), but stacked into one image for the noise, the
        rounding and one JPEG round trip: per region those calls cost more than their
        pixels. Blur stays per region, reflected at the region's own edges. JPEG codes
        8x8 blocks independently, so each region starts on a block row, and a region that
        ends inside a block is padded by repeating its last row and column, as the
        encoder pads an image's edge: no block of a region changes."""
        kernel = self._motion_kernel()
        block = lambda x: -(-x // JPEG_BLOCK) * JPEG_BLOCK  # noqa: E731
        heights = [block(r.shape[0]) for r in radiances]
        stack = np.zeros((sum(heights), max((block(r.shape[1]) for r in radiances), default=0)),
                         np.float32)
        rows = np.cumsum([0] + heights)[:-1]
        noise = (rng.standard_normal(sum(r.size for r in radiances), dtype=np.float32)
                 if self.noise_sigma > 0 else None)
        if noise is not None:
            noise *= np.float32(self.noise_sigma)
        at = 0
        for radiance, gain, y0 in zip(radiances, gains, rows):
            img = radiance * gain
            if self.blur_sigma_px > 0:
                img = cv2.GaussianBlur(img, (0, 0), self.blur_sigma_px,
                                       borderType=cv2.BORDER_REFLECT)
            if kernel is not None:
                img = cv2.filter2D(img, -1, kernel, borderType=cv2.BORDER_REFLECT)
            h, w = img.shape
            region = stack[y0:y0 + h, :w]
            if noise is not None:   # noise + image, in that order: the sums apply() made
                np.add(noise[at:at + img.size].reshape(img.shape), img, out=region)
                at += img.size
            else:
                region[...] = img
        stack += np.float32(0.5)
        out = np.clip(stack, 0, 255, out=stack).astype(np.uint8)
        if self.jpeg_quality is not None and out.size:
            for r, y0 in zip(radiances, rows):
                h, w = r.shape
                out[y0 + h:y0 + block(h), :w] = out[y0 + h - 1, :w]
                out[y0:y0 + block(h), w:block(w)] = out[y0:y0 + block(h), w - 1:w]
            ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(self.jpeg_quality)])
            out = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
        return [out[y0:y0 + r.shape[0], :r.shape[1]] for r, y0 in zip(radiances, rows)]
