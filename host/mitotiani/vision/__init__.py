"""Localization from an overhead camera: frame sources, calibration, ArUco detection,
tracking. See docs/vision.md."""
from .detect import MarkerDetector, marker_poses, small_marker_parameters
from .errors import VisionError
from .geometry import CameraPose, Intrinsics, PlaneMapping
from .localize import Localizer, LocalizerResult, LocalizerSettings
from .sources import (CallbackSource, CameraSource, Frame, FrameSource, ImageFolderSource,
                      VideoFileSource, open_source)
from .track import Tracker, TrackerSettings, TrackState

__all__ = ["CallbackSource", "CameraPose", "CameraSource", "Frame", "FrameSource",
           "ImageFolderSource", "Intrinsics", "Localizer", "LocalizerResult",
           "LocalizerSettings", "MarkerDetector", "PlaneMapping", "TrackState", "Tracker",
           "TrackerSettings",
           "VideoFileSource", "VisionError", "marker_poses", "open_source",
           "small_marker_parameters"]
