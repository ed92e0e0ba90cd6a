"""A plain progress bar on stderr (no extra dependency): one line, redrawn in place on a
terminal and printed every 10 % otherwise, so logs of CI runs stay short."""
from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    def __init__(self, total: float, label: str = "", stream: TextIO | None = None,
                 width: int = 30, enabled: bool = True):
        self.total = max(float(total), 1e-9)
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.enabled = enabled
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self._last_decile = -1
        self._last_draw = 0.0
        self._start = time.monotonic()

    def update(self, done: float, note: str = "") -> None:
        if not self.enabled:
            return
        frac = min(max(done / self.total, 0.0), 1.0)
        now = time.monotonic()
        if self.tty:
            if now - self._last_draw < 0.1 and frac < 1.0:
                return
            self._last_draw = now
            bar = "#" * int(frac * self.width)
            self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {frac * 100:5.1f}% "
                              f"{now - self._start:5.1f}s {note}\033[K")
        else:
            decile = int(frac * 10)
            if decile == self._last_decile:
                return
            self._last_decile = decile
            self.stream.write(f"{self.label} {decile * 10:3d}% {note}\n")
        self.stream.flush()

    def close(self, note: str = "") -> None:
        if self.enabled and self.tty:
            self.update(self.total, note)
            self.stream.write("\n")
            self.stream.flush()
