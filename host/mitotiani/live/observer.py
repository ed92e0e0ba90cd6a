"""What the run loop calls to feed the live page and to take the operator's requests.

Per frame the loop posts a copy of its log table (n x 30 floats, about a microsecond; a
copy, so that a log writer may reuse its buffer) with the links' states and batteries, and
takes the stop/resume changes; per event it posts the record.
With `pace` a lockstep simulation is slowed to `pace` times real time, so that a person
can watch it (a real camera paces itself).
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from mitotiani.live.hold import HoldChange, OperatorHold
from mitotiani.live.snapshot import formation_error
from mitotiani.live.state import LiveState


class LiveObserver:
    def __init__(self, state: LiveState | None = None, hold: OperatorHold | None = None, *,
                 pace: float | None = None, runs: int = 1):
        self.state = state or LiveState()
        self.hold = hold or OperatorHold()
        self.pace = pace
        self.runs, self._begun = runs, 0          # the page shows "run k of runs"
        self._wall0: float | None = None
        self._t0 = 0.0

    # ------------------------------------------------------------ run lifecycle
    def begin(self, cfg: Any) -> None:
        names = [r.name for r in cfg.robots]
        width, height = cfg.workspace_m
        self._begun += 1
        self.state.begin_run({"name": cfg.name, "robots": names, "index": self._begun - 1,
                              "count": max(self.runs, self._begun), "duration_s": cfg.duration_s,
                              "converge_s": cfg.converge_s, "workspace_m": [width, height]})
        self.hold.begin(names)
        self._wall0 = None

    def end(self, frames: int, t_end: float, interrupted: bool) -> None:
        self.state.end_run({"frames": frames, "t_end": t_end, "interrupted": interrupted})

    # ------------------------------------------------------------ per frame and event
    def changes(self) -> list[HoldChange]:
        return self.hold.changes()

    @property
    def held(self) -> np.ndarray:
        return self.hold.held

    def frame(self, t: float, table: np.ndarray, links: Any) -> None:
        battery, states = [], []
        for link in links.links:
            tm = link.telemetry
            battery.append(int(tm.battery_mv) if tm is not None else 0)
            states.append(link.state.value)
        # the formation error of every frame, so that a page opened late gets its history
        self.state.post({"t": t, "table": table.copy(), "held": self.hold.held.copy(),
                         "links": states, "battery_mv": battery,
                         "formation_err": formation_error(table)})
        if self.pace:
            self._wait(t)

    def event(self, record: dict) -> None:
        self.state.event(record)

    def _wait(self, t: float) -> None:
        now = time.monotonic()
        if self._wall0 is None:
            self._wall0, self._t0 = now, t
        ahead = self._wall0 + (t - self._t0) / self.pace - now
        if ahead > 0:
            time.sleep(ahead)
