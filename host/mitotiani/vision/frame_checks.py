"""What a frame must be before the localizer and its filters use it: an 8-bit grey or BGR
image at the calibrated resolution, and a finite capture time no earlier than the
previous frame's. Each refusal names what is wrong and what to do."""
from __future__ import annotations

import math

import numpy as np

from .errors import VisionError

ACCEPTED = "uint8 grey (H, W) or uint8 BGR (H, W, 3)"


def check_image(image, width: int, height: int) -> None:
    if not isinstance(image, np.ndarray):
        kind = "None" if image is None else f"a {type(image).__name__}"
        raise VisionError(f"frame image is {kind}, not an image array; the localizer takes "
                          f"{ACCEPTED} numpy arrays (what cv2.VideoCapture and cv2.imread give)")
    if image.dtype != np.uint8 or not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 3)):
        raise VisionError(f"frame image is {image.dtype} with shape {image.shape}; the localizer "
                          f"takes {ACCEPTED}: convert it first (scale to 0..255 and "
                          "astype(np.uint8); image[..., 0] for one channel; "
                          "cv2.cvtColor(image, cv2.COLOR_BGRA2BGR) for four)")
    if image.shape[:2] != (height, width):
        raise VisionError(f"frame is {image.shape[1]}x{image.shape[0]} but the camera was "
                          f"calibrated at {width}x{height}; set the camera to that resolution "
                          "or calibrate it at this one")


def check_timestamp(t, previous: float) -> float:
    """t as a float; previous is -inf before the first frame. A repeated time is fine
    (no time passed); an earlier one would make the filters predict backwards."""
    if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)):
        raise VisionError(f"frame timestamp {t!r} is not a number of seconds; "
                          "stamp frames with the capture time (float seconds)")
    t = float(t)
    if not math.isfinite(t):
        raise VisionError(f"frame timestamp {t!r} is not a finite number; stamp frames with "
                          "the capture time in seconds (a monotonic clock)")
    if t < previous:
        raise VisionError(f"frame timestamp {t!r} s is before the previous frame's "
                          f"{previous!r} s; frames must come in capture order, stamped "
                          "on one monotonic clock")
    return t
