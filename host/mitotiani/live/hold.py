"""The operator's stop and resume requests, between the page's thread and the run loop.

The server thread files a request at any time; the run loop takes the requests once per
frame, sends the stop frames, holds the stopped robots at zero setpoints and logs each
change. A held robot stays held across the runs of a suite until the operator resumes it:
an emergency stop is not undone by the next run starting.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from collections.abc import Sequence

import numpy as np


@dataclass(frozen=True)
class HoldChange:
    stop: bool                    # True: stop and hold; False: resume
    robots: tuple[int, ...]       # indices into the run's robots
    robot: str | None             # the robot asked for; None: every robot
    requested_t: float            # the run time the page showed when the operator asked
    reason: str

    @property
    def kind(self) -> str:
        return "operator_stop" if self.stop else "operator_resume"


class OperatorHold:
    def __init__(self):
        self._lock = threading.Lock()
        self._requests: list[tuple[bool, str | None, float, str]] = []
        self._held_names: set[str] = set()
        self.names: list[str] = []
        self.held = np.zeros(0, bool)     # per robot of the current run; the loop's to read

    # ------------------------------------------------------------ the server thread
    def request(self, stop: bool, robot: str | None, requested_t: float,
                reason: str = "operator") -> None:
        with self._lock:
            self._requests.append((stop, robot, float(requested_t), reason))

    def held_names(self) -> set[str]:
        with self._lock:
            return set(self._held_names)

    # ------------------------------------------------------------ the run loop
    def begin(self, names: Sequence[str]) -> None:
        """A run starts: robots held in an earlier run are stopped again at its first frame."""
        with self._lock:
            self.names = list(names)
            self.held = np.zeros(len(self.names), bool)
            still = [name for name in self.names if name in self._held_names]
            self._requests[:0] = [(True, name, 0.0, "still held from the previous run")
                                  for name in still]

    def changes(self) -> list[HoldChange]:
        """The requests since the last frame, applied to `held`; unknown robots are ignored."""
        if not self._requests:            # the usual frame: no lock taken
            return []
        with self._lock:
            requests, self._requests = self._requests, []
            out = []
            for stop, robot, t, reason in requests:
                if robot is None:
                    robots = tuple(range(len(self.names)))
                elif robot in self.names:
                    robots = (self.names.index(robot),)
                else:
                    continue
                self.held[list(robots)] = stop
                out.append(HoldChange(stop, robots, robot, t, reason))
            self._held_names = {n for n, h in zip(self.names, self.held) if h}
        return out
