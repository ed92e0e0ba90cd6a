"""Progress over whole runs (tqdm): a bar with the count done, the failures and an ETA,
and one line per finished run. Used instead of the per-frame bar (runner.progress) when
several runs are in flight, whose bars would overwrite each other."""
from __future__ import annotations

import sys

from tqdm import tqdm


class RunsBar:
    def __init__(self, total: int, what: str = "runs", *, enabled: bool = True,
                 skipped: int = 0):
        self.failures = 0
        # Not a terminal (CI, a log file): redraw seldom, the per-run lines tell the story.
        tty = getattr(sys.stderr, "isatty", lambda: False)()
        self._bar = tqdm(total=total, initial=skipped, desc=what, unit="run",
                         file=sys.stderr, disable=not enabled, dynamic_ncols=True,
                         mininterval=0.1 if tty else 10.0, postfix={"failed": 0})

    def finished(self, line: str, *, failed: bool = False) -> None:
        """A run has finished (or failed): print its line above the bar, count it."""
        if failed:
            self.failures += 1
            self._bar.set_postfix(failed=self.failures, refresh=False)
        if not self._bar.disable:
            self._bar.write(line, file=sys.stderr)
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()
