"""The one error type of the control package: a configuration value that cannot be used."""
from __future__ import annotations


class ConfigError(ValueError):
    """A control configuration value is invalid.

    ``key`` is the dotted config key at fault (``topology.adjacency``, ``controller.alpha``),
    ``reason`` says what is wrong and what to do; ``str(err)`` is ``"key: reason"``.
    """

    def __init__(self, key: str, reason: str):
        super().__init__(f"{key}: {reason}")
        self.key = key
        self.reason = reason
