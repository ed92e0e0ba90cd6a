"""The `sil` backend: the firmware core built for the host as a shared library, driven
through its C ABI (firmware/targets/sil/mitotiani_sil.h) with ctypes.

Calls are kept cheap because the world makes three of them per robot per control period:
argument types are plain integers/pointers, the edge array is passed by address, and the
outputs and the UART receive buffer are preallocated."""
from __future__ import annotations

import ctypes
import os
from pathlib import Path

import numpy as np

from mitotiani_sim.plant import EDGE_DTYPE

from . import register

ABI_VERSION = 1
_UART_CAP = 512
_libs: dict[str, ctypes.CDLL] = {}


def _load(path: str | os.PathLike) -> ctypes.CDLL:
    key = str(Path(path).resolve())
    lib = _libs.get(key)
    if lib is not None:
        return lib
    if not Path(key).is_file():
        raise FileNotFoundError(f"SIL library {key} does not exist; build it with "
                                "mitotiani.firmware.build.build_sil()")
    lib = ctypes.CDLL(key)
    vp, u32, u8 = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_uint8
    lib.mt_sil_abi_version.restype = u32
    lib.mt_sil_abi_version.argtypes = []
    lib.mt_sil_create.restype = vp
    lib.mt_sil_create.argtypes = [u8]
    lib.mt_sil_destroy.argtypes = [vp]
    lib.mt_sil_destroy.restype = None
    lib.mt_sil_reset.argtypes = [vp]
    lib.mt_sil_reset.restype = None
    lib.mt_sil_advance.argtypes = [vp, u32, vp, u32]
    lib.mt_sil_advance.restype = u32
    lib.mt_sil_outputs.argtypes = [vp, vp, vp]
    lib.mt_sil_outputs.restype = None
    lib.mt_sil_uart_write.argtypes = [vp, ctypes.c_char_p, u32]
    lib.mt_sil_uart_write.restype = u32
    lib.mt_sil_uart_read.argtypes = [vp, vp, u32]
    lib.mt_sil_uart_read.restype = u32
    version = lib.mt_sil_abi_version()
    if version != ABI_VERSION:
        raise RuntimeError(f"SIL library {key} has ABI version {version}, this simulator "
                           f"speaks {ABI_VERSION}: rebuild the library or update mitotiani_sim")
    _libs[key] = lib
    return lib


def default_library() -> Path:
    """The project's SIL library, built (or taken from its cache) by the firmware build."""
    from mitotiani.firmware.build import build_sil
    return Path(build_sil())


class SilBackend:
    """One robot's firmware in the SIL library."""

    def __init__(self, robot_id: int = 0, library: str | os.PathLike | None = None):
        if not 0 <= int(robot_id) <= 255:
            raise ValueError(f"robot id must be 0..255, got {robot_id!r}")
        self.library = Path(library) if library is not None else default_library()
        self._lib = _load(self.library)
        self.robot_id = int(robot_id)
        self._h = self._lib.mt_sil_create(self.robot_id)
        if not self._h:
            raise RuntimeError(f"mt_sil_create({robot_id}) failed in {self.library}")
        self._out = np.zeros(2, dtype=np.float32)
        self._out_l = self._out.ctypes.data
        self._out_r = self._out_l + 4
        self._rx = ctypes.create_string_buffer(_UART_CAP)
        self._rx_addr = ctypes.addressof(self._rx)
        self._advance = self._lib.mt_sil_advance
        self._outputs = self._lib.mt_sil_outputs
        self._read = self._lib.mt_sil_uart_read

    def advance(self, t_us: int, edges: np.ndarray) -> int:
        if len(edges) and edges.dtype != EDGE_DTYPE:
            raise TypeError(f"edges must have dtype {EDGE_DTYPE}, got {edges.dtype}")
        edges = np.ascontiguousarray(edges)
        return self._advance(self._h, t_us & 0xFFFFFFFF, edges.ctypes.data if len(edges) else None, len(edges))

    def outputs(self) -> tuple[float, float]:
        self._outputs(self._h, self._out_l, self._out_r)
        return float(self._out[0]), float(self._out[1])

    def outputs_into(self, address: int) -> None:
        """Write (left, right) as two float32 at `address` (the world's duty array)."""
        self._outputs(self._h, address, address + 4)

    def c_abi(self) -> tuple:
        """(handle, advance, outputs, uart_read, rx address, rx capacity): the raw ABI calls,
        for the world's per-period loop where every Python-level call counts."""
        return self._h, self._advance, self._outputs, self._read, self._rx_addr, _UART_CAP

    def uart_write(self, data: bytes) -> int:
        return self._lib.mt_sil_uart_write(self._h, bytes(data), len(data)) if data else 0

    def uart_read(self) -> bytes:
        chunks = []
        while True:
            n = self._read(self._h, self._rx_addr, _UART_CAP)
            if n:
                chunks.append(self._rx.raw[:n])
            if n < _UART_CAP:
                return b"".join(chunks)

    def reset(self) -> None:
        self._lib.mt_sil_reset(self._h)

    def close(self) -> None:
        if self._h:
            self._lib.mt_sil_destroy(self._h)
            self._h = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


register("sil", SilBackend)
