"""The fleet call's interface (fleet_run.FleetRun) for backends that have no fleet call
(pil, or any other FirmwareBackend): each robot's firmware called in turn through its own
methods, so that the world runs one tick path whatever the backend."""
from __future__ import annotations

import ctypes
from collections.abc import Sequence

import numpy as np

from ..plant import EDGE_DTYPE
from .base import FirmwareBackend

NO_EDGES = np.zeros(0, EDGE_DTYPE)


class RobotByRobot:
    """fws: each robot's firmware; duty: the world's (n, 2) duties, written in place;
    edge_starts: (n + 1,) intp, where robot i's edges start in the buffer at edges_at
    (the plant's, updated in place by it)."""

    def __init__(self, fws: Sequence[FirmwareBackend], duty: np.ndarray,
                 edge_starts: np.ndarray):
        n = self.n = len(fws)
        self._fws, self._duty = list(fws), duty
        self.clock = np.zeros(n, np.uint32)          # set before each run
        self.ticks = np.zeros(n, np.uint64)
        self.rx_lost = [0] * n
        self._rx: list[bytes] = [b""] * n
        self._tx: list[bytes] = [b""] * n
        self.delivered: list[tuple[int, int]] = []   # (robot, bytes) handed to run
        self.edges_at: int | None = None
        self.set_edge_starts(edge_starts)

    def deliver(self, i: int, data: bytes) -> None:
        """Bytes arriving at robot i's UART at the start of the next run."""
        self._rx[i] = data
        self.delivered.append((i, len(data)))

    def set_edge_starts(self, edge_starts: np.ndarray) -> None:
        self.edge_starts = edge_starts

    def run(self, first: int = 0, count: int | None = None) -> int:
        """Robots [first, first + count) (default: all; threads may run disjoint shares):
        each one's received bytes into its UART (what its receive buffer refuses is lost,
        as on the MCU), its firmware run to its clock with its edges, its duties and what
        it transmitted read out. Returns how many bytes they transmitted."""
        last = self.n if count is None else first + count
        starts, size = self.edge_starts, EDGE_DTYPE.itemsize
        sent = 0
        for i in range(first, last):
            fw, data = self._fws[i], self._rx[i]
            if data:
                self._rx[i] = b""
                self.rx_lost[i] += len(data) - fw.uart_write(data)
            begin, end = int(starts[i]), int(starts[i + 1])
            edges = np.frombuffer((ctypes.c_char * (size * (end - begin))).from_address(
                self.edges_at + size * begin), EDGE_DTYPE) if end > begin else NO_EDGES
            self.ticks[i] += fw.advance(int(self.clock[i]), edges)
            self._duty[i] = fw.outputs()
            self._tx[i] = fw.uart_read()
            sent += len(self._tx[i])
        return sent

    def collect(self, sent: int) -> list[tuple[int, bytes]]:
        """After the runs (sent: the bytes they transmitted): (robot, bytes it sent) for
        every robot that sent any."""
        self.delivered.clear()
        return [(i, data) for i, data in enumerate(self._tx) if data] if sent else []
