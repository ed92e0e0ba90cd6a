"""The host's end of a simulated robot link, found by robot name (for `sim://<name>`)."""
from __future__ import annotations

import threading
import weakref
from collections.abc import Callable

from .model import Link


class HostEnd:
    """What a host serial port sees of one robot: writes go into the link towards the
    robot at the current simulated time; reads return what has arrived by then."""

    def __init__(self, name: str, link: Link, clock: Callable[[], float], realtime: Callable[[], bool]):
        self.name = name
        self.link = link
        self._down, self._up = link.to_robot, link.to_host
        self.clock = clock                  # simulated seconds
        self.realtime = realtime            # is a thread advancing the world to wall time?
        self.lock = threading.Lock()        # the world may advance in another thread
        self._rx = bytearray()
        self.open_ports = 0

    def write(self, data: bytes) -> int:
        """data: bytes (the port hands them over as pyserial's to_bytes made them)."""
        with self.lock:
            self._down.send(data, self.clock())
        return len(data)

    def _pull(self) -> None:
        self._rx += self._up.receive(self.clock())

    def in_waiting(self) -> int:
        with self.lock:
            self._pull()
            return len(self._rx)

    def read(self, size: int) -> bytes:
        with self.lock:
            if not self._rx:           # the usual case: hand over what arrived, no copies
                got = self._up.receive(self.clock())
                if len(got) <= size:
                    return got
                self._rx += got
            else:
                self._pull()
            out = bytes(self._rx[:size])
            del self._rx[:size]
            return out

    def reset_input(self) -> None:
        with self.lock:
            self._pull()
            self._rx.clear()


_ends: weakref.WeakValueDictionary[str, HostEnd] = weakref.WeakValueDictionary()
_registry_lock = threading.Lock()


def register(end: HostEnd) -> None:
    """Make `sim://<end.name>` reach this robot. The newest world wins a name."""
    with _registry_lock:
        _ends[end.name] = end


def unregister(end: HostEnd) -> None:
    with _registry_lock:
        if _ends.get(end.name) is end:
            del _ends[end.name]


def lookup(name: str) -> HostEnd:
    with _registry_lock:
        end = _ends.get(name)
        names = sorted(_ends.keys())
    if end is None:
        known = ", ".join(names) if names else "none: no simulated world is running in this process"
        raise LookupError(f"no simulated robot named {name!r} (robots: {known})")
    return end
