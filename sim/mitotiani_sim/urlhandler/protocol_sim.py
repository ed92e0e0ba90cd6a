"""`sim://<robot-name>`: a pyserial port onto a robot of a simulated world in this process.

Reads never wait in lockstep: they return what the link has delivered by the current
simulated time (the world's clock moves only when someone calls world.advance). In
real-time mode (the world advanced by a thread) a read with a timeout waits for data up to
that many wall-clock seconds, like a real port."""
from __future__ import annotations

import time
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialException, to_bytes

from mitotiani_sim.link.endpoint import lookup
from mitotiani_sim.urlhandler.virtual_port import VirtualPort


class Serial(VirtualPort):
    def __init__(self, *args, **kwargs):
        self._end = None
        super().__init__(*args, **kwargs)

    def open(self):
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        self._end = self.from_url(self._port)
        self._end.open_ports += 1
        self.is_open = True

    def from_url(self, url: str):
        parts = urllib.parse.urlsplit(url)
        name = (parts.netloc + parts.path).strip("/")
        if parts.scheme != "sim" or not name:
            raise SerialException(f"expected sim://<robot-name>, got {url!r}")
        if parts.query:
            raise SerialException(f"sim:// takes no options, got {parts.query!r} in {url!r}")
        try:
            return lookup(name)
        except LookupError as exc:
            raise SerialException(str(exc)) from None

    def close(self):
        if self.is_open and self._end is not None:
            self._end.open_ports -= 1
        self.is_open = False
        self._end = None

    def _reconfigure_port(self):
        pass   # the radio link's own baud rate applies; the host side setting is irrelevant

    @property
    def in_waiting(self) -> int:
        if not self.is_open:
            raise PortNotOpenError()
        return self._end.in_waiting()

    def read(self, size: int = 1) -> bytes:
        if not self.is_open:
            raise PortNotOpenError()
        data = self._end.read(size)
        if data or not self._timeout or not self._end.realtime():
            return data
        deadline = time.monotonic() + self._timeout
        out = bytearray(data)
        while len(out) < size and time.monotonic() < deadline:
            time.sleep(0.001)
            out += self._end.read(size - len(out))
        return bytes(out)

    def write(self, data) -> int:
        if not self.is_open:
            raise PortNotOpenError()
        return self._end.write(data if type(data) is bytes else to_bytes(data))

    def reset_input_buffer(self):
        if not self.is_open:
            raise PortNotOpenError()
        self._end.reset_input()

    def reset_output_buffer(self):
        if not self.is_open:
            raise PortNotOpenError()
