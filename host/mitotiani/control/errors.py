"""The project's one configuration error: a value that cannot be used, named by its key.

The control package raises it with the key it was given; the config model
(mitotiani.config) raises the same class with the file it read as ``source``."""
from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value is invalid.

    ``key`` is the dotted config key at fault (``topology.adjacency``, ``controller.alpha``),
    ``reason`` says what is wrong and what to do, ``source`` names the file when known;
    ``str(err)`` is ``"key: reason"``, or ``"source: key: reason"``.
    """

    def __init__(self, key: str, reason: str, source: str = ""):
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {reason}")
        self.key = key
        self.reason = reason
        self.source = source
