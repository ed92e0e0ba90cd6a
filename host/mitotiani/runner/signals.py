"""SIGTERM and SIGHUP (a `kill`, a closed terminal, a service manager stopping the job)
stop a job the way Ctrl-C does: they raise `Stopped`, a KeyboardInterrupt, in the main
thread, so the run loop stops every robot, closes the log and the report covers what ran.
Without this the host dies at once and only the firmware's watchdog stops the robots.

Inside a run loop (`deferred()`) the signal is only noted and the loop raises it at its
next frame (`raise_pending()`): raised from the handler it could land inside compiled code
(the simulator's numba plant turned it into a SystemError), or between two halves of a
frame. A second signal while one is pending raises at once, so a stuck loop still stops."""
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
        if raised and _pending is None:
            return                             # the stop is under way: let it complete
        raised = True
        if _deferring and _pending is None:
            _note(Stopped(signum))
            return
        raise Stopped(signum)

    previous = {s: signal.signal(s, handler) for s in STOPPING}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


_deferring = False
_pending: Stopped | None = None


def _note(exc: Stopped) -> None:
    global _pending
    _pending = exc


@contextmanager
def deferred() -> Iterator[None]:
    """A run loop that calls raise_pending() every frame: signals wait for it."""
    global _deferring, _pending
    outer, _deferring = _deferring, True
    try:
        yield
    finally:
        _deferring = outer
        if not outer:
            _pending = None


def raise_pending() -> None:
    """Raise the stop a signal asked for since the last frame, if any."""
    global _pending
    if _pending is not None:
        exc, _pending = _pending, None
        raise exc
