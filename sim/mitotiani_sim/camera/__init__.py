"""The simulated overhead camera: the one camera model and renderer of the project."""
from . import fast
from .effects import Effects
from .model import CameraConfigError, CameraModel
from .renderer import Occluder, Renderer

__all__ = ["fast", "CameraConfigError", "CameraModel", "Effects", "Occluder", "Renderer"]
