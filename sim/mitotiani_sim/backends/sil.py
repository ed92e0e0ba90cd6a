"""The `sil` backend: the firmware core built for the host as a shared library, driven
through its C ABI (firmware/targets/sil/mitotiani_sil.h) with ctypes (ctypes_backend.py)."""
from __future__ import annotations

import ctypes
import os
from pathlib import Path

from . import register
from .fleet_run import RUN_SIGNATURE
from .ctypes_backend import COMMON_SIGNATURES, AbiMismatch, CtypesBackend, key_bytes, load_library

ABI_VERSION = 1
SIGNATURES = {**COMMON_SIGNATURES, "create": (ctypes.c_void_p, [ctypes.c_uint8]),
              "create_with_key": (ctypes.c_void_p, [ctypes.c_uint8, ctypes.c_char_p])}


def _load(path: str | os.PathLike) -> ctypes.CDLL:
    key = Path(path).resolve()
    if not key.is_file():
        raise FileNotFoundError(f"SIL library {key} does not exist; build it with "
                                "mitotiani.firmware.build.build_sil()")
    try:
        lib = load_library(key, "mt_sil_", SIGNATURES, ABI_VERSION)
    except AbiMismatch as exc:
        raise RuntimeError(f"SIL library {key} has ABI version {exc.args[0]}, this simulator "
                           f"speaks {ABI_VERSION}: rebuild the library or update mitotiani_sim") from None
    run = getattr(lib, "mt_sil_run", None)      # the fleet call (mitotiani_sil_fleet.h)
    if run is not None:
        run.restype, run.argtypes = RUN_SIGNATURE
    return lib


def default_library() -> Path:
    """The project's SIL library, built (or taken from its cache) by the firmware build."""
    from mitotiani.firmware.build import build_sil
    return Path(build_sil())


class SilBackend(CtypesBackend):
    """One robot's firmware in the SIL library."""

    prefix = "mt_sil_"

    def __init__(self, robot_id: int = 0, library: str | os.PathLike | None = None, robot=None,
                 key: bytes | None = None):
        # `robot` (the world's robot description) is accepted for every backend; the SIL
        # core has nothing to build from it. `key`: the robot's 16-byte MAC key (None: the
        # test key), as the AVR image reads it from its EEPROM.
        if not 0 <= int(robot_id) <= 255:
            raise ValueError(f"robot id must be 0..255, got {robot_id!r}")
        self.library = Path(library) if library is not None else default_library()
        self._lib = _load(self.library)
        self.robot_id = int(robot_id)
        handle = self._lib.mt_sil_create(self.robot_id) if key is None else \
            self._lib.mt_sil_create_with_key(self.robot_id, key_bytes(key))
        if not handle:
            raise RuntimeError(f"mt_sil_create({robot_id}) failed in {self.library}")
        self._bind(handle)

    @staticmethod
    def fleet_options(options: dict) -> dict:
        """The library looked up once for a whole fleet (backends.fleet_options)."""
        return options if options.get("library") is not None else {**options, "library": default_library()}

    def fleet_abi(self) -> tuple | None:
        """(handle, mt_sil_run) for the world's one call per period for all its robots
        (backends/fleet_run.py); None when the library predates the fleet call."""
        run = getattr(self._lib, "mt_sil_run", None)
        return None if run is None else (self._h, run)


register("sil", SilBackend)
