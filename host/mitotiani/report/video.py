"""A short annotated video of a run: desired (ring) and measured (dot) positions of each
robot drawn over the camera view, written with cv2.VideoWriter ('mp4v').

When no camera frames exist (fast pose mode), `topdown_video` draws the same annotations
over a plain top view of the workspace, from the log alone.
"""
from __future__ import annotations

from pathlib import Path
from collections.abc import Sequence

import cv2
import numpy as np

from mitotiani.runner.log import RunData

# Distinct BGR colours, one per robot (cycled).
_COLOURS = [(40, 40, 230), (40, 180, 40), (230, 120, 30), (200, 40, 200), (30, 200, 220),
            (120, 120, 120), (0, 120, 255), (255, 0, 120)]


class VideoError(RuntimeError):
    """The video file could not be opened for writing."""


class AnnotatedVideo:
    """Collects at most `seconds` of frames; `add` returns False once it is full."""

    def __init__(self, path: str | Path, fps: float, size: tuple[int, int], seconds: float = 10.0,
                 scale: float = 0.5):
        self.path = Path(path)
        self.scale = scale
        self.size = (int(size[0] * scale), int(size[1] * scale))
        self.max_frames = int(round(seconds * fps))
        self.frames = 0
        self._writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"),
                                       float(fps), self.size)
        if not self._writer.isOpened():
            raise VideoError(f"cannot write {self.path} with the 'mp4v' codec")

    @property
    def full(self) -> bool:
        return self.frames >= self.max_frames

    def add(self, image: np.ndarray, t: float, desired_px: np.ndarray, measured_px: np.ndarray,
            names: Sequence[str]) -> bool:
        if self.full:
            return False
        img = cv2.resize(image, self.size, interpolation=cv2.INTER_AREA)
        if img.ndim == 2:
            img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        d = np.asarray(desired_px, float) * self.scale
        m = np.asarray(measured_px, float) * self.scale
        for i, name in enumerate(names):
            c = _COLOURS[i % len(_COLOURS)]
            if np.all(np.isfinite(d[i])):
                cv2.circle(img, _pt(d[i]), 9, c, 2, cv2.LINE_AA)
            if np.all(np.isfinite(m[i])):
                cv2.circle(img, _pt(m[i]), 4, c, -1, cv2.LINE_AA)
                if np.all(np.isfinite(d[i])):
                    cv2.line(img, _pt(m[i]), _pt(d[i]), c, 1, cv2.LINE_AA)
                cv2.putText(img, name, _pt(m[i] + (8, -8)), cv2.FONT_HERSHEY_SIMPLEX, 0.45, c, 1,
                            cv2.LINE_AA)
        cv2.putText(img, f"t = {t:6.2f} s   ring: desired, dot: measured", (10, 22),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 2, cv2.LINE_AA)
        cv2.putText(img, f"t = {t:6.2f} s   ring: desired, dot: measured", (10, 22),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
        self._writer.write(img)
        self.frames += 1
        return True

    def close(self) -> Path:
        self._writer.release()
        return self.path


def _pt(p: np.ndarray) -> tuple[int, int]:
    return int(round(p[0])), int(round(p[1]))


def topdown_video(run: RunData, path: str | Path, seconds: float = 10.0,
                  size: tuple[int, int] = (1280, 720)) -> Path:
    """The first `seconds` of a run drawn over a top view of the workspace."""
    ws = run.meta.get("config", {}).get("workspace_m", [4.13, 2.32])
    fps = float(run.meta.get("config", {}).get("camera", {}).get("fps", 30.0))
    px_per_m = min(size[0] / ws[0], size[1] / ws[1]) * 0.95
    centre = np.array(size, float) / 2

    def to_px(xy: np.ndarray) -> np.ndarray:
        return centre + xy * np.array([px_per_m, -px_per_m])   # y up on the floor, down in images

    background = np.full((size[1], size[0], 3), 235, np.uint8)
    half = np.array(ws) / 2
    cv2.rectangle(background, _pt(to_px(-half)), _pt(to_px(half)), (90, 90, 90), 2)
    video = AnnotatedVideo(path, fps, size, seconds)
    try:
        for k in range(min(len(run.t), video.max_frames)):
            video.add(background, float(run.t[k]), to_px(run.desired[k]),
                      to_px(run.measured[k]), run.robots)
    finally:
        video.close()
    return Path(path)
