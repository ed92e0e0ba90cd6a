"""Timing of a link: timeouts, retries, backoff. All times in seconds on the link's clock."""
from __future__ import annotations

from dataclasses import dataclass

from mitotiani.robot import RobotDescription, load_robot


@dataclass(frozen=True)
class LinkSettings:
    baud: int = 38400
    open_timeout_s: float = 10.0       # opening /dev/rfcommN makes the radio connection: seconds
    # Hello and config are retried until answered: on a lossy radio (5 % of bytes lost) one
    # hello in six gets its identity back. The first wait covers an SPP round trip (25-40 ms
    # each way) with room to spare; each further wait is retry_backoff times longer, up to
    # retry_wait_max_s, so a slow link is not flooded.
    handshake_timeout_s: float = 0.3   # wait for identity after the first hello
    handshake_tries: int = 30
    config_timeout_s: float = 0.3      # wait for config_reply after the first config
    config_tries: int = 30
    retry_backoff: float = 1.5
    retry_wait_max_s: float = 0.6
    silence_timeout_s: float = 1.0     # no valid frame for this long while ready: lost
    # No byte at all for this long while telemetry flows: the radio is down, lost at once.
    # Bytes that fail their CRC still count as the radio being up (a lossy link is not a
    # lost one). None: only silence_timeout_s watches the link.
    quiet_timeout_s: float | None = None
    ping_interval_s: float = 0.4       # pings keep RTT measured and the link alive
    backoff_initial_s: float = 0.25
    backoff_max_s: float = 5.0
    read_block_s: float = 0.05         # threaded mode only: longest blocking read
    rtt_max_age_s: float = 2.0         # older echoes may belong to the previous seq wrap
    rtt_window: int = 256              # samples kept for median / p95

    def __post_init__(self) -> None:
        for name in ("open_timeout_s", "handshake_timeout_s", "silence_timeout_s", "ping_interval_s",
                     "config_timeout_s", "backoff_initial_s", "backoff_max_s",
                     "read_block_s", "rtt_max_age_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"LinkSettings.{name} must be > 0, got {getattr(self, name)!r}")
        if self.quiet_timeout_s is not None and not self.quiet_timeout_s > 0:
            raise ValueError(f"LinkSettings.quiet_timeout_s must be > 0 or None, got {self.quiet_timeout_s!r}")
        if self.silence_timeout_s <= self.ping_interval_s:
            raise ValueError(f"LinkSettings.silence_timeout_s ({self.silence_timeout_s}) must exceed "
                             f"ping_interval_s ({self.ping_interval_s}): pings keep a quiet link alive")
        if min(self.handshake_tries, self.config_tries, self.rtt_window, self.baud) < 1:
            raise ValueError("LinkSettings: handshake_tries, config_tries, rtt_window and baud must be >= 1")
        if not self.retry_backoff >= 1.0 or not self.retry_wait_max_s > 0:
            raise ValueError(f"LinkSettings: retry_backoff must be >= 1 and retry_wait_max_s > 0, got "
                             f"{self.retry_backoff!r}, {self.retry_wait_max_s!r}")

    def retry_wait_s(self, first_s: float, tries: int) -> float:
        """How long to wait for the answer to the tries-th attempt (1-based)."""
        return min(first_s * self.retry_backoff ** (tries - 1), max(first_s, self.retry_wait_max_s))

    def retry_budget_s(self, first_s: float, tries: int) -> float:
        """How long `tries` attempts take when none is answered."""
        return sum(self.retry_wait_s(first_s, k) for k in range(1, tries + 1))

    @property
    def connect_budget_s(self) -> float:
        """How long connecting may take: the port open plus every hello try."""
        return (self.open_timeout_s + self.handshake_timeout_s
                + self.retry_budget_s(self.handshake_timeout_s, self.handshake_tries))

    @property
    def config_budget_s(self) -> float:
        """How long configuring may take: every config try, and one more wait."""
        return self.config_timeout_s + self.retry_budget_s(self.config_timeout_s, self.config_tries)

    @staticmethod
    def for_robot(robot: RobotDescription | None = None) -> LinkSettings:
        """Baud from the robot description; silence timeout covers five telemetry periods,
        the quiet timeout two and a half: telemetry jitter (±15 ms of radio latency) never
        trips it, and with the check made at each poll (30 Hz in lockstep) a drop is
        noticed within three periods of the last byte heard."""
        robot = robot or load_robot()
        return LinkSettings(baud=robot.link.baud,
                            silence_timeout_s=max(1.0, 5.0 / robot.link.telemetry_hz),
                            quiet_timeout_s=2.5 / robot.link.telemetry_hz)
