"""Plain-text table of link statuses, one robot per row."""
from __future__ import annotations

import math
from collections.abc import Sequence

from mitotiani.links.link_status import LinkStatus

COLUMNS = ("robot", "url", "state", "id", "firmware", "fingerprint", "rtt echo ms (med/p95)",
           "rtt ping ms (med/p95)", "battery", "status", "sent", "unechoed", "rx missing",
           "rejected", "robot rejected", "overruns", "drops", "error")


def _ms(summary) -> str:
    if summary.count == 0 or math.isnan(summary.median_s):
        return "-"
    return f"{summary.median_s * 1e3:.1f}/{summary.p95_s * 1e3:.1f}"


def _by_reason(counts: dict) -> str:
    return ",".join(f"{k}={v}" for k, v in sorted(counts.items()) if v) or "0"


def _fingerprint(s: LinkStatus) -> str:
    if s.robot_fingerprint is None:
        return "-"
    return f"0x{s.robot_fingerprint:08X} {'ok' if s.fingerprint_ok else 'MISMATCH'}"


def status_row(s: LinkStatus) -> dict[str, str]:
    c = s.counters
    rejected = _by_reason(c.rejected)
    return {
        "robot": s.name, "url": s.url, "state": str(s.state),
        "id": "-" if s.robot_id is None else str(s.robot_id),
        "firmware": s.firmware or "-", "fingerprint": _fingerprint(s),
        "rtt echo ms (med/p95)": _ms(s.rtt_echo), "rtt ping ms (med/p95)": _ms(s.rtt_ping),
        "battery": "-" if s.battery_v is None else f"{s.battery_v:.2f} V",
        "status": ",".join(s.status_flags) or "-",
        "sent": str(c.setpoints_sent), "unechoed": str(c.setpoints_unechoed),
        "rx missing": str(c.rx_frames_missing), "rejected": rejected,
        "robot rejected": _by_reason(s.robot_rejected) if s.robot_rejected else "-",
        "overruns": "-" if s.loop_overruns is None else str(s.loop_overruns), "drops": str(c.drops),
        "error": s.last_error or "",
    }


def format_status_table(statuses: Sequence[LinkStatus]) -> str:
    rows = [status_row(s) for s in statuses]
    cols = [c for c in COLUMNS if c != "error" or any(r["error"] for r in rows)]
    widths = {c: max([len(c)] + [len(r[c]) for r in rows]) for c in cols}
    lines = ["  ".join(c.ljust(widths[c]) for c in cols)]
    lines += ["  ".join(r[c].ljust(widths[c]) for c in cols) for r in rows]
    return "\n".join(line.rstrip() for line in lines)
