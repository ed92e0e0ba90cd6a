"""What the page is shown: the current run, its latest frame and its recent events.

The run loop only drops its latest frame into a one-slot mailbox (a reference swap under a
lock, no JSON); the server thread turns a frame into JSON when it pushes, once per
frame however many pages watch. A page that connects late gets the run, the recent events
and the latest frame at once.
"""
from __future__ import annotations

import json
import threading
from collections import deque
from typing import Any

from mitotiani.live.snapshot import frame_message

EVENTS_KEPT = 200
# The formation error's history for a page that connects late: one point per push period
# at most, and never more than HISTORY_KEPT (a long run keeps every other point).
HISTORY_STEP_S = 0.05
HISTORY_KEPT = 2000


class LiveState:
    def __init__(self):
        self._lock = threading.Lock()
        self._frame: dict[str, Any] | None = None
        self._frame_id = 0
        self._json: tuple[int, str] | None = None     # (frame id, its JSON)
        self._run: dict[str, Any] | None = None
        self._run_id = 0
        self._events: deque[tuple[int, dict]] = deque(maxlen=EVENTS_KEPT)
        self._event_id = 0
        self._history: list[tuple[float, float]] = []   # (t, formation error)
        self.latest_t = 0.0                           # run time of the latest frame

    # ------------------------------------------------------------ the run loop
    def begin_run(self, header: dict[str, Any]) -> None:
        with self._lock:
            self._run_id += 1
            self._run = {"type": "run", "id": self._run_id, **header}
            self._frame, self._json = None, None
            self._events.clear()
            self._history = []
            self.latest_t = 0.0

    def end_run(self, summary: dict[str, Any]) -> None:
        with self._lock:
            if self._run is not None:
                self._run = {**self._run, "ended": summary}

    def post(self, frame: dict[str, Any]) -> None:
        """The one-slot mailbox: the newest frame replaces any the server has not sent."""
        with self._lock:
            self._frame = frame
            self._frame_id += 1
            self.latest_t = t = frame["t"]
            err = frame.get("formation_err")
            if err is not None and (not self._history or t - self._history[-1][0] >= HISTORY_STEP_S):
                self._history.append((round(t, 4), round(err, 5)))
                if len(self._history) > HISTORY_KEPT:
                    self._history = self._history[::2]

    def event(self, record: dict[str, Any]) -> None:
        with self._lock:
            self._event_id += 1
            self._events.append((self._event_id, record))

    # ------------------------------------------------------------ the server thread
    def updates(self, event_id: int) -> tuple[dict[str, Any] | None, int, list[dict]]:
        """(the run's header, the latest event id, the events after `event_id`), taken
        together so that a new run's events never arrive before its header."""
        with self._lock:
            new = [record for i, record in self._events if i > event_id]
            return self._run, self._event_id, new

    def history(self) -> list[tuple[float, float]]:
        """The formation error so far: (t, error) pairs."""
        with self._lock:
            return list(self._history)

    def frame_json(self) -> tuple[int, str | None]:
        """(frame id, the latest frame as a JSON message), serialised once per frame."""
        with self._lock:
            frame_id, frame, cached = self._frame_id, self._frame, self._json
        if frame is None:
            return frame_id, None
        if cached is not None and cached[0] == frame_id:
            return cached
        text = json.dumps(frame_message(frame), allow_nan=False, separators=(",", ":"))
        with self._lock:
            self._json = (frame_id, text)
        return frame_id, text
