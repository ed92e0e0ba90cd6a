"""`hc05://<name>`: a pyserial port onto a simulated HC-05 module's UART (mitotiani_sim.hc05).

The port's baud rate is the host UART's: the module hears it right only at its own baud.
The module answers as soon as a command line is complete, so a read that finds nothing
waits out its timeout, as on a real port where nothing more is coming."""
from __future__ import annotations

import time
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialException, to_bytes

from mitotiani_sim.hc05 import lookup
from mitotiani_sim.urlhandler.virtual_port import VirtualPort


class Serial(VirtualPort):
    def __init__(self, *args, **kwargs):
        self._module = None
        self._rx = bytearray()
        super().__init__(*args, **kwargs)

    def open(self):
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        parts = urllib.parse.urlsplit(self._port)
        name = (parts.netloc + parts.path).strip("/")
        if parts.scheme != "hc05" or not name or parts.query:
            raise SerialException(f"expected hc05://<module-name>, got {self._port!r}")
        try:
            self._module = lookup(name)
        except LookupError as exc:
            raise SerialException(str(exc)) from None
        self._rx.clear()
        self.is_open = True

    def close(self):
        self.is_open = False
        self._module = None

    def _reconfigure_port(self):
        pass   # the baud rate is read at every write

    def _check_open(self):
        if not self.is_open:
            raise PortNotOpenError()

    @property
    def in_waiting(self) -> int:
        self._check_open()
        return len(self._rx)

    def read(self, size: int = 1) -> bytes:
        self._check_open()
        if not self._rx and self._timeout:
            time.sleep(self._timeout)
        out = bytes(self._rx[:size])
        del self._rx[:size]
        return out

    def write(self, data) -> int:
        self._check_open()
        data = to_bytes(data)
        self._rx += self._module.receive(data, self._baudrate)
        return len(data)

    def reset_input_buffer(self):
        self._check_open()
        self._rx.clear()

    def reset_output_buffer(self):
        self._check_open()
