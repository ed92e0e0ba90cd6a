"""Link states and the change events a link reports."""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class LinkState(str, Enum):  # noqa: UP042 - StrEnum would change str(state) in messages
    CLOSED = "closed"              # not opened yet, or closed by the user
    CONNECTING = "connecting"      # first attempt to open the port
    HANDSHAKING = "handshaking"    # port open, hello sent, waiting for identity
    READY = "ready"                # identity checked: setpoints flow
    LOST = "lost"                  # was ready, then the port failed or the robot went silent
    RECONNECTING = "reconnecting"  # retrying to open the port, with backoff
    FAILED = "failed"              # will not retry: see the link's last_error

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class StateChange:
    link: str
    old: LinkState
    new: LinkState
    time_s: float                  # on the link's clock
    reason: str
    error: Exception | None = None

    def __str__(self) -> str:
        return f"[{self.time_s:.3f}] {self.link}: {self.old} -> {self.new}: {self.reason}"
