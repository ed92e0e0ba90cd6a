"""The ctypes plumbing shared by every firmware backend behind the mitotiani_sil.h C ABI
(`mt_sil_*` for the SIL library, `mt_pil_*` for the PIL harness): loading and typing the
library once per path, the per-robot handle, and the cheap calls the world makes robot by
robot when the library has no fleet call (argument types are plain integers/pointers, the
edge array is passed by address, the outputs and the UART receive buffer are preallocated)."""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from mitotiani_sim.plant import EDGE_DTYPE

UART_CAP = 512
_vp, _u32, _u8 = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_uint8
# The common ABI without its prefix; create is per backend (PIL takes the ELF path first).
COMMON_SIGNATURES = {
    "abi_version": (_u32, []),
    "destroy": (None, [_vp]),
    "reset": (None, [_vp]),
    "advance": (_u32, [_vp, _u32, _vp, _u32]),
    "outputs": (None, [_vp, _vp, _vp]),
    "uart_write": (_u32, [_vp, ctypes.c_char_p, _u32]),
    "uart_read": (_u32, [_vp, _vp, _u32]),
}
_libs: dict[tuple[str, str], ctypes.CDLL] = {}


class AbiMismatch(RuntimeError):
    """The library speaks another ABI version than this simulator."""


def load_library(path: Path, prefix: str, signatures: dict, abi_version: int) -> ctypes.CDLL:
    """The library at `path` with every `prefix + name` of `signatures` typed (restype,
    argtypes), loaded once per path; AbiMismatch when its abi_version() differs."""
    key = (str(path), prefix)
    lib = _libs.get(key)
    if lib is not None:
        return lib
    lib = ctypes.CDLL(str(path))
    for name, (res, args) in signatures.items():
        fn = getattr(lib, prefix + name)
        fn.restype, fn.argtypes = res, args
    version = getattr(lib, prefix + "abi_version")()
    if version != abi_version:
        raise AbiMismatch(version)
    _libs[key] = lib
    return lib


def key_bytes(key: bytes) -> bytes:
    """A robot's MAC key as the create_with_key calls take it: exactly 16 bytes (they read 16)."""
    if not isinstance(key, (bytes, bytearray)) or len(key) != 16:
        size = len(key) if isinstance(key, (bytes, bytearray)) else type(key).__name__
        raise ValueError(f"a robot key is 16 bytes, got {size}")
    return bytes(key)


class CtypesBackend:
    """One firmware instance behind the C ABI with symbol prefix `prefix` ("mt_sil_").
    Subclasses load `self._lib`, then call `_bind(handle)`."""

    prefix = ""
    releases_gil = True     # ctypes drops the GIL in every foreign call: robots can step in parallel
    _h = None

    def _bind(self, handle) -> None:
        p, lib = self.prefix, self._lib
        self._h = handle
        self._out = np.zeros(2, dtype=np.float32)
        self._out_l = self._out.ctypes.data
        self._rx = ctypes.create_string_buffer(UART_CAP)
        self._rx_addr = ctypes.addressof(self._rx)
        self._advance = getattr(lib, p + "advance")
        self._outputs = getattr(lib, p + "outputs")
        self._read = getattr(lib, p + "uart_read")
        self._write = getattr(lib, p + "uart_write")
        self._reset = getattr(lib, p + "reset")
        self._destroy = getattr(lib, p + "destroy")

    def _advance_raw(self, t_us: int, edges: np.ndarray) -> int:
        if len(edges) and edges.dtype != EDGE_DTYPE:
            raise TypeError(f"edges must have dtype {EDGE_DTYPE}, got {edges.dtype}")
        edges = np.ascontiguousarray(edges)
        return self._advance(self._h, t_us & 0xFFFFFFFF, edges.ctypes.data if len(edges) else None, len(edges))

    def advance(self, t_us: int, edges: np.ndarray) -> int:
        return self._advance_raw(t_us, edges)

    def outputs(self) -> tuple[float, float]:
        self._outputs(self._h, self._out_l, self._out_l + 4)
        return float(self._out[0]), float(self._out[1])

    def outputs_into(self, address: int) -> None:
        """Write (left, right) as two float32 at `address` (the world's duty array)."""
        self._outputs(self._h, address, address + 4)

    def uart_write(self, data: bytes) -> int:
        return self._write(self._h, bytes(data), len(data)) if data else 0

    def uart_read(self) -> bytes:
        chunks = []
        while True:
            n = self._read(self._h, self._rx_addr, UART_CAP)
            if n:
                chunks.append(self._rx.raw[:n])
            if n < UART_CAP:
                return b"".join(chunks)

    def reset(self) -> None:
        self._reset(self._h)

    def close(self) -> None:
        if self._h:
            self._destroy(self._h)
            self._h = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
