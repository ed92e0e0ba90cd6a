"""A frame of the run as the page's JSON message: one list per quantity, robot by index.

Runs in the server thread. NaN (not measured) becomes null, since JSON has no NaN.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from mitotiani.runner.log import COLUMNS

_C = {name: i for i, name in enumerate(COLUMNS)}
# log column -> (message key, decimals); 0.01 mm and 1e-5 rad are far below what is seen
_FIELDS = {"x": ("x", 5), "y": ("y", 5), "theta": ("theta", 5), "xd": ("xd", 5),
           "yd": ("yd", 5), "err": ("err", 5), "wl_cmd": ("wl_cmd", 4),
           "wr_cmd": ("wr_cmd", 4), "speed_l": ("speed_l", 4), "speed_r": ("speed_r", 4),
           "rtt_ms": ("rtt_ms", 1)}
_COUNTS = {"seen": "seen", "stopped": "stopped", "drops": "drops"}


def formation_error(table: np.ndarray) -> float | None:
    """The mean error over the robots seen (docs/experiments.md); None when none is."""
    seen = table[:, _C["seen"]] > 0
    if not seen.any():
        return None
    return float(table[seen, _C["err"]].mean())


def _floats(column: np.ndarray, decimals: int) -> list[float | None]:
    return [round(v, decimals) if math.isfinite(v) else None for v in column.tolist()]


def frame_message(frame: dict[str, Any]) -> dict[str, Any]:
    table = frame["table"]
    msg: dict[str, Any] = {"type": "frame", "t": round(float(frame["t"]), 4),
                           "stage": int(table[0, _C["stage"]]) if len(table) else 0}
    for column, (key, decimals) in _FIELDS.items():
        msg[key] = _floats(table[:, _C[column]], decimals)
    for column, key in _COUNTS.items():
        msg[key] = [int(v) if math.isfinite(v) else None for v in table[:, _C[column]].tolist()]
    err = frame["formation_err"]
    msg["formation_err"] = None if err is None or not math.isfinite(err) else round(err, 5)
    msg["held"] = [bool(h) for h in frame["held"]]
    msg["link"] = list(frame["links"])
    msg["battery_v"] = [mv / 1000.0 if mv and mv > 0 else None for mv in frame["battery_mv"]]
    return msg
