"""SIGTERM and SIGHUP (a `kill`, a closed terminal, a service manager stopping the job)
stop a job the way Ctrl-C does: they raise `Stopped`, a KeyboardInterrupt, in the main
thread, so the run loop stops every robot, closes the log and the report covers what ran.
Without this the host dies at once and only the firmware's watchdog stops the robots."""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from collections.abc import Iterator

STOPPING = (signal.SIGTERM, signal.SIGHUP) if hasattr(signal, "SIGHUP") else (signal.SIGTERM,)


class Stopped(KeyboardInterrupt):
    """The job was asked to stop by a signal; its exit code is 128 + the signal's number."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """While inside, the signals of STOPPING raise Stopped once; a repeat while the robots
    are being stopped is ignored so that the stop completes."""
    if threading.current_thread() is not threading.main_thread():
        yield                                  # handlers can only be set in the main thread
        return
    raised = False

    def handler(signum, frame):
        nonlocal raised
        if not raised:
            raised = True
            raise Stopped(signum)

    previous = {s: signal.signal(s, handler) for s in STOPPING}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
