"""Frame sources: the host's only view of the camera, real or simulated. Every source
has `read() -> Frame | None` (None: no more frames), `close()`, and is a context manager."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable, Iterable, Iterator

import cv2
import numpy as np

from .errors import VisionError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")


@dataclass(frozen=True)
class Frame:
    timestamp_s: float   # capture time: monotonic clock, file time, or simulated time
    image: np.ndarray    # (H, W) grey or (H, W, 3) BGR uint8
    # When the host received it, on the same clock (None: at capture). The gap is the
    # camera's exposure-to-host latency; a controller predicts its poses across it.
    delivered_s: float | None = None


class FrameSource:
    def read(self) -> Frame | None:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self) -> FrameSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __iter__(self) -> Iterator[Frame]:
        while (frame := self.read()) is not None:
            yield frame


class CameraSource(FrameSource):
    """A live camera by index (0) or device path (/dev/video2). Frames are delivered at
    the monotonic clock right after grab(), before the (slower) decode; the capture time is
    that minus ``latency_s``, the camera's exposure-to-grab delay (USB cameras buffer and
    transfer a frame or so: it cannot be measured from the host, so it is given)."""

    def __init__(self, device: int | str, width: int | None = None, height: int | None = None,
                 fps: float | None = None, latency_s: float = 0.0):
        if not latency_s >= 0:
            raise VisionError(f"camera latency must be >= 0 s, got {latency_s!r}")
        self._latency = float(latency_s)
        self._cap = cv2.VideoCapture(device)
        if not self._cap.isOpened():
            raise VisionError(f"cannot open camera {device!r}: check that it is plugged in, "
                              "not used by another program, and that you may read it "
                              "(Linux: the 'video' group; list devices with `v4l2-ctl --list-devices`)")
        for prop, value in ((cv2.CAP_PROP_FRAME_WIDTH, width), (cv2.CAP_PROP_FRAME_HEIGHT, height),
                            (cv2.CAP_PROP_FPS, fps)):
            if value:
                self._cap.set(prop, value)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) the camera says it delivers: not always the size asked for."""
        return (int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
                int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))

    def read(self) -> Frame | None:
        if not self._cap.grab():
            return None
        t = time.monotonic()
        ok, image = self._cap.retrieve()
        return Frame(t - self._latency, image, delivered_s=t) if ok else None

    def close(self) -> None:
        self._cap.release()


class VideoFileSource(FrameSource):
    """A recorded video; timestamps are the container's presentation times."""

    def __init__(self, path: str | Path):
        path = Path(path)
        if not path.is_file():
            raise VisionError(f"video file {path} does not exist")
        self._cap = cv2.VideoCapture(str(path))
        if not self._cap.isOpened():
            raise VisionError(f"cannot decode video {path}: not a video OpenCV can read")
        self._fps = self._cap.get(cv2.CAP_PROP_FPS) or 30.0
        self._index = 0

    def read(self) -> Frame | None:
        ok, image = self._cap.read()
        if not ok:
            return None
        t_ms = self._cap.get(cv2.CAP_PROP_POS_MSEC)
        t = t_ms / 1000.0 if t_ms > 0 or self._index == 0 else self._index / self._fps
        self._index += 1
        return Frame(t, image)

    def close(self) -> None:
        self._cap.release()


class ImageFolderSource(FrameSource):
    """The images of a folder in name order; frame k is at k / fps seconds."""

    def __init__(self, folder: str | Path, fps: float = 30.0, grey: bool = True):
        folder = Path(folder)
        if not folder.is_dir():
            raise VisionError(f"image folder {folder} does not exist")
        if fps <= 0:
            raise VisionError(f"fps must be > 0, got {fps}")
        self.paths = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.paths:
            raise VisionError(f"image folder {folder} holds no images ({', '.join(IMAGE_SUFFIXES)})")
        self._fps, self._index = fps, 0
        self._flag = cv2.IMREAD_GRAYSCALE if grey else cv2.IMREAD_COLOR

    def read(self) -> Frame | None:
        if self._index >= len(self.paths):
            return None
        path = self.paths[self._index]
        image = cv2.imread(str(path), self._flag)
        if image is None:
            raise VisionError(f"cannot read image {path}: corrupt or not an image")
        frame = Frame(self._index / self._fps, image)
        self._index += 1
        return frame


class CallbackSource(FrameSource):
    """Frames from a function (the simulator's renderer): `produce()` returns a Frame,
    a (timestamp_s, image) pair, or None when done."""

    def __init__(self, produce: Callable[[], Frame | tuple[float, np.ndarray] | None],
                 on_close: Callable[[], None] | None = None):
        self._produce, self._on_close = produce, on_close

    @classmethod
    def from_iterable(cls, frames: Iterable[Frame | tuple[float, np.ndarray]]) -> CallbackSource:
        it = iter(frames)
        return cls(lambda: next(it, None))

    def read(self) -> Frame | None:
        item = self._produce()
        if item is None or isinstance(item, Frame):
            return item
        t, image = item
        return Frame(float(t), image)

    def close(self) -> None:
        if self._on_close:
            self._on_close()


def open_source(spec: str | int, fps: float = 30.0) -> FrameSource:
    """A camera index ("0"), a device ("/dev/video2"), a video file or an image folder."""
    if isinstance(spec, int) or (isinstance(spec, str) and spec.isdigit()):
        return CameraSource(int(spec))
    path = Path(spec)
    if str(spec).startswith("/dev/"):
        return CameraSource(str(spec))
    if path.is_dir():
        return ImageFolderSource(path, fps)
    if path.is_file():
        return VideoFileSource(path)
    raise VisionError(f"frame source {spec!r}: no such camera index, device, video file or folder")
