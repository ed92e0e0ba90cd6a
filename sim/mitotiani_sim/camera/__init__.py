"""The simulated overhead camera: the one camera model and renderer of the project."""
from .effects import Effects
from .model import CameraConfigError, CameraModel
from .renderer import Occluder, Renderer

__all__ = ["CameraConfigError", "CameraModel", "Effects", "Occluder", "Renderer"]
