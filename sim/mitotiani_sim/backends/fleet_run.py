"""The SIL library's fleet call (firmware/targets/sil/mitotiani_sil_fleet.h) as the world
drives it: the fleet's arrays (robot handles, clocks, received bytes, duties, transmit
buffers, tick counts) allocated once as numpy arrays that an `mt_sil_fleet` points into,
then one foreign call per period for every robot (or one per thread's share of them)."""
from __future__ import annotations

import ctypes
from collections.abc import Callable, Sequence

import numpy as np

from .ctypes_backend import UART_CAP

_vp = ctypes.c_void_p


class MtSilFleet(ctypes.Structure):
    _fields_ = [("robots", _vp), ("t_us", _vp), ("rx", _vp), ("rx_len", _vp), ("duty", _vp),
                ("tx", _vp), ("tx_len", _vp), ("ticks", _vp), ("tx_cap", ctypes.c_uint32)]


RUN_SIGNATURE = (ctypes.c_uint32, [_vp, _vp, _vp, ctypes.c_uint32, ctypes.c_uint32])


class FleetRun:
    """handles: each robot's mt_sil; run: the library's mt_sil_run; duty: the world's
    (n, 2) float32 duties, written in place; edge_starts: (n + 1,) intp, where robot i's
    edges start, updated in place by the plant; uart_read(i): what robot i transmitted
    beyond its transmit buffer."""

    def __init__(self, handles: Sequence[int], run: Callable, duty: np.ndarray,
                 edge_starts: np.ndarray, uart_read: Callable[[int], bytes]):
        n = self.n = len(handles)
        if duty.shape != (n, 2) or duty.dtype != np.float32 or not duty.flags.c_contiguous:
            raise ValueError(f"the fleet call writes (n, 2) contiguous float32 duties, got "
                             f"{duty.dtype} {duty.shape}")
        self._run, self._uart_read = run, uart_read
        self._robots = np.array(handles, np.uintp)
        self.clock = np.zeros(n, np.uint32)          # set before each run
        # Each robot's received bytes in a bytearray the C call reads by address: filled by
        # slice assignment (a copy without a foreign call); never resized, only replaced.
        self._rx: list[bytearray] = [bytearray()] * n
        self._rx_pins: list = [None] * n     # what holds each bytearray's size fixed
        self._rx_at = np.zeros(n, np.uintp)
        for i in range(n):
            self._rx_buffer(i, 64)
        self._rx_len = np.zeros(n, np.uint32)
        self._duty = duty
        self._tx = np.zeros((n, UART_CAP), np.uint8)
        self._tx_rows = [memoryview(row) for row in self._tx]
        self._tx_len = np.zeros(n, np.uint32)
        self.ticks = np.zeros(n, np.uint64)
        self.rx_lost = [0] * n
        self._arrays = MtSilFleet(*(a.ctypes.data for a in (
            self._robots, self.clock, self._rx_at, self._rx_len, duty, self._tx, self._tx_len,
            self.ticks)), UART_CAP)
        # The call's arguments as ctypes objects made once (half the cost of converting
        # ints every call); the addresses that move are updated in place.
        self._fleet = _vp(ctypes.addressof(self._arrays))
        self._edges_p, self._starts_p = _vp(), _vp()
        self._whole = (self._fleet, self._edges_p, self._starts_p, ctypes.c_uint32(0), ctypes.c_uint32(n))
        # Python ints in and out without numpy scalars (a few per period).
        self._rx_lens, self._tx_lens = memoryview(self._rx_len), memoryview(self._tx_len)
        self._delivered: list[tuple[int, int]] = []
        self.delivered = self._delivered       # read only: (robot, bytes) handed to run
        self.set_edge_starts(edge_starts)

    @property
    def edges_at(self) -> int | None:
        """Address of the edges the next run reads (the plant's buffer; kept alive by the
        caller)."""
        return self._edges_p.value

    @edges_at.setter
    def edges_at(self, address: int | None) -> None:
        self._edges_p.value = address

    def deliver(self, i: int, data: bytes) -> None:
        """Bytes arriving at robot i's UART at the start of the next run."""
        n = len(data)
        buf = self._rx[i]
        if len(buf) < n:               # room for twice as many, so that this is rare
            buf = self._rx_buffer(i, 2 * n)
        buf[:n] = data                 # as long as the data: copied in place
        self._rx_lens[i] = n
        self._delivered.append((i, n))

    def _rx_buffer(self, i: int, size: int) -> bytearray:
        buf = self._rx[i] = bytearray(size)
        self._rx_pins[i] = pin = (ctypes.c_char * size).from_buffer(buf)   # resizing it now raises
        self._rx_at[i] = ctypes.addressof(pin)
        return buf

    def set_edge_starts(self, edge_starts: np.ndarray) -> None:
        """Where robot i's edges start ((n + 1,) intp, read in place at every run)."""
        n = self.n
        if edge_starts.shape != (n + 1,) or edge_starts.dtype != np.intp or not edge_starts.flags.c_contiguous:
            raise ValueError(f"the fleet call reads (n + 1,) contiguous intp edge starts, got "
                             f"{edge_starts.dtype} {edge_starts.shape}")
        self.edge_starts, self._starts_p.value = edge_starts, edge_starts.ctypes.data

    def run(self, first: int = 0, count: int | None = None) -> int:
        """Robots [first, first + count) (default: all; threads may run disjoint shares),
        with the edges at address edges_at (kept alive by the caller). Returns how many
        bytes they transmitted."""
        if first == 0 and count is None:
            return self._run(*self._whole)
        return self._run(self._fleet, self._edges_p, self._starts_p, first,
                         self.n - first if count is None else count)

    def collect(self, sent: int) -> list[tuple[int, bytes]]:
        """After the runs (sent: the bytes they transmitted): count the bytes the receive
        buffers refused, and give (robot, bytes it sent) for every robot that sent any."""
        if self._delivered:
            lens = self._rx_lens
            for i, n in self._delivered:
                self.rx_lost[i] += n - lens[i]
                lens[i] = 0
            self._delivered.clear()
        if not sent:
            return []
        out = []
        for i, n in enumerate(self._tx_lens.tolist()):
            if n:
                data = self._tx_rows[i][:n].tobytes()
                out.append((i, data + self._uart_read(i) if n == UART_CAP else data))
        return out
