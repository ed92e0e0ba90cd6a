"""Firmware backends by name: `create("sil", robot_id=0)`; `create("pil", ...)` once the
PIL harness registers itself (importing its module calls `register("pil", factory)`)."""
from __future__ import annotations

import importlib

from .base import BackendFactory, FirmwareBackend

_FACTORIES: dict[str, BackendFactory] = {}
# Backends that register themselves when their module is imported.
_MODULES = {"sil": "mitotiani_sim.backends.sil", "pil": "mitotiani_sim.pil"}


def register(name: str, factory: BackendFactory) -> None:
    _FACTORIES[name] = factory


def available() -> list[str]:
    return sorted(set(_FACTORIES) | set(_MODULES))


def _factory(name: str) -> BackendFactory:
    if name not in _FACTORIES and name in _MODULES:
        try:
            importlib.import_module(_MODULES[name])
        except ImportError as exc:
            raise ValueError(f"firmware backend {name!r} is not available here: {exc}") from exc
    if name not in _FACTORIES:
        raise ValueError(f"unknown firmware backend {name!r}; choose one of {available()}")
    return _FACTORIES[name]


def create(name: str, **kwargs) -> FirmwareBackend:
    """A new firmware instance of backend `name` (keyword arguments go to its factory)."""
    return _factory(name)(**kwargs)


def fleet_options(name: str, options: dict) -> dict:
    """`options` for every robot of a fleet, with what each robot would work out alike
    worked out once by the factory's `fleet_options` when it has one (sil: its library,
    whose lookup hashes every firmware source)."""
    shared = getattr(_factory(name), "fleet_options", None)
    return options if shared is None else shared(options)


__all__ = ["FirmwareBackend", "create", "fleet_options", "register", "available"]
