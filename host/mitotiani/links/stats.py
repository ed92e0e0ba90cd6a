"""Round-trip times and loss accounting of one link; pure bookkeeping on caller-given times."""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

SEQ_MOD = 256  # the frame header's sequence number is one byte


@dataclass(frozen=True)
class RttSummary:
    count: int
    median_s: float
    p95_s: float
    last_s: float

    @staticmethod
    def of(samples: deque) -> RttSummary:
        if not samples:
            nan = float("nan")
            return RttSummary(0, nan, nan, nan)
        arr = np.fromiter(samples, float, len(samples))
        return RttSummary(len(arr), float(np.median(arr)), float(np.percentile(arr, 95)), float(arr[-1]))


class SeqClock:
    """Send time of every sequence number still in flight, for RTT from an echoed seq.

    With a one-byte seq, an echo is matched to the latest send of that seq; echoes older
    than ``max_age_s`` are ignored (they could belong to the previous wrap).
    """

    def __init__(self, max_age_s: float):
        # A plain list: one item per setpoint and per telemetry frame, where numpy's
        # per-call cost would dominate.
        self._sent_at: list[float | None] = [None] * SEQ_MOD
        self.max_age_s = max_age_s

    def sent(self, seq: int, t: float) -> None:
        self._sent_at[seq % SEQ_MOD] = float(t)

    def rtt(self, seq: int, now: float) -> float | None:
        t0 = self._sent_at[seq % SEQ_MOD]
        if t0 is None:
            return None
        dt = now - t0
        if dt < 0 or dt > self.max_age_s:
            return None
        return float(dt)

    def clear(self) -> None:
        self._sent_at = [None] * SEQ_MOD


@dataclass
class LinkCounters:
    """What went wrong and how often; see docs/links.md for the meaning of each."""

    setpoints_sent: int = 0
    setpoints_echoed: int = 0       # distinct setpoint seqs seen in telemetry.last_setpoint_seq
    setpoints_not_ready: int = 0    # setpoints asked for while the link was not ready (not sent)
    telemetry_received: int = 0
    rx_frames_missing: int = 0      # gaps in the robot's own frame sequence numbers
    pings_sent: int = 0
    pongs_received: int = 0
    unexpected_messages: int = 0    # host-to-robot messages arriving from the robot (echo, crossed wires)
    tx_errors: int = 0              # writes that failed or timed out
    drops: int = 0                  # times the link went from ready to lost
    reconnects: int = 0             # times it came back to ready after a drop
    robot_resets: int = 0           # robot uptime went backwards or its handshake flag fell
    rejected: dict = field(default_factory=dict)  # reason name -> frames the host rejected

    @property
    def setpoints_unechoed(self) -> int:
        """Upper bound on lost setpoints: exact only when telemetry is at least as fast as setpoints."""
        return max(0, self.setpoints_sent - self.setpoints_echoed)


class RttStats:
    """Recent RTT samples from echoed setpoint seqs and from ping/pong."""

    def __init__(self, window: int = 256):
        self.echo: deque = deque(maxlen=window)
        self.ping: deque = deque(maxlen=window)

    def echo_summary(self) -> RttSummary:
        return RttSummary.of(self.echo)

    def ping_summary(self) -> RttSummary:
        return RttSummary.of(self.ping)
