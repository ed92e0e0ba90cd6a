"""A read-only picture of one link for tables, logs and the `mitotiani robots` command."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from mitotiani import protocol
from mitotiani.links.state import LinkState
from mitotiani.links.stats import LinkCounters, RttSummary

# telemetry.rx_<reason> fields, named like the host's own reject reasons
_ROBOT_RX_REASONS = ("bad_cobs", "bad_length", "bad_crc", "unknown_id", "bad_version")


def status_names(bits: int) -> list[str]:
    """Schema names of the set bits of telemetry.status, in bit order."""
    status = protocol.Status(int(bits))
    return [flag.name.lower() for flag in protocol.Status if flag in status]


@dataclass(frozen=True)
class LinkStatus:
    name: str
    url: str
    state: LinkState
    robot_id: int | None
    firmware: str | None
    robot_fingerprint: int | None
    fingerprint_ok: bool | None
    rtt_echo: RttSummary
    rtt_ping: RttSummary
    battery_v: float | None
    status_flags: tuple[str, ...]
    robot_rejected: dict          # the robot's own receive rejects by reason, from telemetry
    loop_overruns: int | None
    counters: LinkCounters
    last_error: str | None

    @staticmethod
    def of(link) -> LinkStatus:
        ident, tm = link.identity, link.telemetry
        fp = link.robot_fingerprint
        battery = None
        if tm is not None and int(tm.battery_mv) > 0:
            battery = int(tm.battery_mv) / 1000.0
        return LinkStatus(
            name=link.name, url=link.url, state=link.state,
            robot_id=None if ident is None else int(ident.robot_id),
            firmware=None if ident is None else f"{ident.fw_major}.{ident.fw_minor}.{ident.fw_patch}",
            robot_fingerprint=fp,
            fingerprint_ok=None if fp is None else fp == link.fingerprint,
            rtt_echo=link.rtt.echo_summary(), rtt_ping=link.rtt.ping_summary(),
            battery_v=battery,
            status_flags=tuple(status_names(tm.status)) if tm is not None else (),
            robot_rejected={} if tm is None else {
                reason: int(getattr(tm, f"rx_{reason}")) for reason in _ROBOT_RX_REASONS},
            loop_overruns=None if tm is None else int(tm.loop_overruns),
            counters=dataclasses.replace(link.counters, rejected=dict(link.counters.rejected)),
            last_error=None if link.last_error is None else str(link.last_error),
        )
