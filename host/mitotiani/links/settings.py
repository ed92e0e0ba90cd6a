"""Timing of a link: timeouts, retries, backoff. All times in seconds on the link's clock."""
from __future__ import annotations

from dataclasses import dataclass

from mitotiani.robot import RobotDescription, load_robot


@dataclass(frozen=True)
class LinkSettings:
    baud: int = 38400
    open_timeout_s: float = 10.0       # opening /dev/rfcommN makes the radio connection: seconds
    handshake_timeout_s: float = 0.5   # per hello; Bluetooth SPP adds 25-40 ms each way
    handshake_tries: int = 4
    silence_timeout_s: float = 1.0     # no valid frame for this long while ready: lost
    ping_interval_s: float = 0.4       # pings keep RTT measured and the link alive
    config_timeout_s: float = 1.0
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
        if self.silence_timeout_s <= self.ping_interval_s:
            raise ValueError(f"LinkSettings.silence_timeout_s ({self.silence_timeout_s}) must exceed "
                             f"ping_interval_s ({self.ping_interval_s}): pings keep a quiet link alive")
        if self.handshake_tries < 1 or self.rtt_window < 1 or self.baud <= 0:
            raise ValueError("LinkSettings: handshake_tries, rtt_window and baud must be >= 1")

    @property
    def connect_budget_s(self) -> float:
        """How long connecting may take: the port open plus every hello try."""
        return self.open_timeout_s + self.handshake_timeout_s * (self.handshake_tries + 1)

    @staticmethod
    def for_robot(robot: RobotDescription | None = None) -> "LinkSettings":
        """Baud from the robot description; silence timeout covers five telemetry periods."""
        robot = robot or load_robot()
        return LinkSettings(baud=robot.link.baud,
                            silence_timeout_s=max(1.0, 5.0 / robot.link.telemetry_hz))
