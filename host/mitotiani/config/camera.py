"""``[camera]``: where frames come from, their size and rate, the ArUco dictionary, the
calibration files and the delay from exposure to the host."""
from __future__ import annotations

from pathlib import Path

from pydantic import Field, ValidationInfo, field_validator
from pydantic.dataclasses import dataclass

from mitotiani.config.types import TABLE, Flag, NonNegative, Positive, Text, context

# A USB camera at 30 fps: about half the exposure, a frame in the driver's buffer and the
# transfer, 40-70 ms in the field; an assumption, not a measurement (docs/experiments.md).
DEFAULT_CAMERA_LATENCY_S = 0.05
MAX_CAMERA_LATENCY_S = 1.0
# Below 5 fps setpoints arrive less often than the firmware's 300 ms watchdog allows and
# the run's log may hold no frame at all; above 240 fps (the fastest USB cameras) a
# simulated run renders and controls that many frames per simulated second for nothing.
MIN_FPS, MAX_FPS = 5.0, 240.0


@dataclass(frozen=True, config=TABLE)
class CameraConfig:
    source: str = "sim"         # "sim", a device index ("0"), a device path or a video file
    width: int = Field(1280, strict=True, gt=0)
    height: int = Field(720, strict=True, gt=0)
    fps: Positive = 30.0
    dictionary: Text = "DICT_4X4_50"    # cv2.aruco predefined dictionary name
    intrinsics: Text | None = None      # OpenCV FileStorage YAML from `mitotiani calibrate camera`
    floor: Text | None = None           # floor calibration from `mitotiani calibrate floor`
    markers: Text | None = None         # marker placements from `mitotiani calibrate markers`
    # Exposure to host delivery (docs/experiments.md): simulated, and stamped on live frames.
    latency_s: NonNegative = DEFAULT_CAMERA_LATENCY_S
    predict: Flag = True        # predict poses across the latency to the control time

    @field_validator("source", mode="before")
    @classmethod
    def _device(cls, value: object) -> object:
        if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
            return str(value)           # camera index 0 written without quotes
        if not isinstance(value, str) or not value:
            raise ValueError(f'expected "sim", a device index ("0"), a device path or a video '
                             f"file, got {value!r}")
        return value

    @field_validator("intrinsics", "floor", "markers")
    @classmethod
    def _beside_the_config(cls, path: str | None, info: ValidationInfo) -> str | None:
        base = context(info).get("base")
        if path is None or base is None or Path(path).is_absolute():
            return path
        return str(Path(base) / path)

    @field_validator("fps")
    @classmethod
    def _rate(cls, fps: float) -> float:
        if not MIN_FPS <= fps <= MAX_FPS:
            raise ValueError(f"must be between {MIN_FPS:g} and {MAX_FPS:g} frames per second, "
                             f"got {fps:g}")
        return fps

    @field_validator("latency_s")
    @classmethod
    def _plausible(cls, latency: float) -> float:
        if latency > MAX_CAMERA_LATENCY_S:
            raise ValueError(f"must be at most {MAX_CAMERA_LATENCY_S:g} s (exposure to host; "
                             f"tens of ms for a USB camera), got {latency:g} s")
        return latency
