"""What the world needs from a robot's firmware, whichever way it runs."""
from __future__ import annotations

from typing import Protocol, runtime_checkable
from collections.abc import Callable

import numpy as np


@runtime_checkable
class FirmwareBackend(Protocol):
    """One robot's firmware. Times are µs since the last reset (uint32, wrapping)."""

    def advance(self, t_us: int, edges: np.ndarray) -> int:
        """Run the firmware up to t_us, applying encoder edges (plant.EDGE_DTYPE, sorted,
        all at or before t_us) at their times. Returns the number of control ticks run."""

    def outputs(self) -> tuple[float, float]:
        """Signed PWM duties (left, right) in [-1, 1] as the H-bridge sees them now."""

    def uart_write(self, data: bytes) -> int:
        """Bytes arriving at the MCU's UART; returns how many it accepted (the rest are lost,
        as on the MCU when its receive buffer is full)."""

    def uart_read(self) -> bytes:
        """Bytes the firmware has transmitted since the last call."""

    def reset(self) -> None:
        """Power cycle: time restarts at 0, motors off until a new handshake."""

    def close(self) -> None:
        """Release the firmware instance."""


BackendFactory = Callable[..., FirmwareBackend]
