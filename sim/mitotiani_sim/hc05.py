"""A simulated HC-05 Bluetooth module on its UART side, as `mitotiani radio setup` sees it.

It follows the HC-03/05 AT command set: in AT mode (button / KEY high at power-up) it
talks at 38400 baud, takes CRLF-terminated commands and answers `OK`, `+KEY:value` then
`OK`, or `ERROR:(n)` (n in hex) for an unknown command or a bad parameter. In data mode it
talks at its AT+UART baud and answers nothing: what it gets goes over the radio. Bytes sent
at another baud than the module's arrive garbled, both ways. The firmware profiles carry
the differences between module firmwares that docs/links.md lists.

Reach one with the pyserial URL `hc05://<name>` once it is served (`serve`); importing
`mitotiani_sim` registers that handler (urlhandler/protocol_hc05.py).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

AT_BAUD = 38400
BAUDS = (4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, 1382400)

# Error codes of the datasheet's table used here (hex on the wire).
E_COMMAND, E_NAME_TOO_LONG, E_NO_NAME = 0x0, 0x3, 0x4
E_PIN_EMPTY, E_PIN_TOO_LONG, E_ROLE, E_BAUD, E_STOP, E_PARITY = 0xF, 0x10, 0x11, 0x12, 0x13, 0x14
E_FORM = 0x1D      # 3.0 firmware: a parameter in the wrong form (an unquoted PIN)


@dataclass(frozen=True)
class Firmware:
    """How one module firmware differs from another."""
    version: str
    pin_quoted: bool            # AT+PSWD= wants "1234" in quotes; bare gives ERROR:(1D)
    pin_query: str              # the PIN query it knows ("PSWD" or "PIN"); the other: ERROR:(0)
    pin_key: str                # the answer's key: +PSWD:1234 or +PIN:"1234"
    name_query_needs_key: bool  # AT+NAME? stays silent unless the button is held
    line_end: bytes = b"\r\n"   # what ends its answers
    pad: str = ""               # appended to every answer line (some modules send a space)


FIRMWARE_2_0 = Firmware("2.0-20100601", pin_quoted=False, pin_query="PSWD", pin_key="PSWD",
                        name_query_needs_key=True)
FIRMWARE_3_0 = Firmware("3.0-20170601", pin_quoted=True, pin_query="PSWD", pin_key="PIN",
                        name_query_needs_key=False)


def garble(data: bytes) -> bytes:
    """What a UART at the wrong baud makes of ``data``: other bytes, with the top bit set so
    that no line end (CR, LF) survives."""
    return bytes(0x80 | ((b * 37 + 11) & 0x7F) for b in data)


class Hc05Module:
    def __init__(self, firmware: Firmware = FIRMWARE_2_0, *, at_mode: bool = True,
                 key_held: bool = True, name: str = "HC-05", pin: str = "1234",
                 uart: tuple[int, int, int] = (9600, 0, 0), role: int = 0):
        self.firmware = firmware
        self.at_mode = at_mode          # powered up with the button held (full AT mode)
        self.key_held = key_held        # the button is still held down
        self.name, self.pin, self.uart, self.role = name, pin, uart, role
        self.commands: list[str] = []   # every complete line received in AT mode
        self.radio_bytes = bytearray()  # what data mode would send over the radio
        self._line = bytearray()

    @property
    def baud(self) -> int:
        """The module's UART baud: 38400 in AT mode, the AT+UART setting in data mode."""
        return AT_BAUD if self.at_mode else self.uart[0]

    def power_cycle(self, key_held: bool) -> None:
        """Power off and on; holding the button at power-up enters AT mode."""
        self.at_mode = self.key_held = key_held
        self._line.clear()

    def receive(self, data: bytes, sender_baud: int) -> bytes:
        """Bytes from the host's UART at ``sender_baud`` in, the module's answer out (as
        the host's UART at that baud receives it)."""
        wrong_baud = sender_baud != self.baud
        if wrong_baud:
            data = garble(data)
        if not self.at_mode:
            self.radio_bytes += data
            return b""
        self._line += data
        out = []
        while b"\r\n" in self._line:
            raw, _, rest = bytes(self._line).partition(b"\r\n")
            self._line = bytearray(rest)
            line = raw.decode("latin-1")
            self.commands.append(line)
            out += [(text + self.firmware.pad).encode("latin-1") + self.firmware.line_end
                    for text in self._answer(line)]
        answer = b"".join(out)
        return garble(answer) if wrong_baud else answer

    # ------------------------------------------------------------------ commands
    def _answer(self, line: str) -> list[str]:
        if line == "AT":
            return ["OK"]
        if not line.startswith("AT+"):
            return _error(E_COMMAND)
        command, eq, param = line[3:].partition("=")
        if not eq:
            return self._query(command[:-1]) if command.endswith("?") else _error(E_COMMAND)
        setter = {"NAME": self._set_name, "PSWD": self._set_pswd, "UART": self._set_uart,
                  "ROLE": self._set_role}.get(command)
        return setter(param) if setter is not None else _error(E_COMMAND)

    def _query(self, what: str) -> list[str]:
        fw = self.firmware
        if what == "VERSION":
            values = [f"+VERSION:{fw.version}"]
        elif what == "NAME":
            if fw.name_query_needs_key and not self.key_held:
                return []
            values = [f"+NAME:{self.name}"]
        elif what == fw.pin_query:
            values = [f'+{fw.pin_key}:"{self.pin}"' if fw.pin_quoted else f"+{fw.pin_key}:{self.pin}"]
        elif what == "UART":
            values = ["+UART:{},{},{}".format(*self.uart)]
        elif what == "ROLE":
            values = [f"+ROLE:{self.role}"]
        else:
            return _error(E_COMMAND)
        return values + ["OK"]

    def _set_name(self, name: str) -> list[str]:
        if not name:
            return _error(E_NO_NAME)
        if len(name.encode("latin-1")) > 32:
            return _error(E_NAME_TOO_LONG)
        self.name = name
        return ["OK"]

    def _set_pswd(self, param: str) -> list[str]:
        quoted = len(param) >= 2 and param[0] == param[-1] == '"'
        if self.firmware.pin_quoted:
            if not quoted:
                return _error(E_FORM)
            param = param[1:-1]
        pin = param               # assumed: 2.0 stores what it is given, quotes included
        if not pin:
            return _error(E_PIN_EMPTY)
        if len(pin) > 16:
            return _error(E_PIN_TOO_LONG)
        self.pin = pin
        return ["OK"]

    def _set_uart(self, param: str) -> list[str]:
        parts = param.split(",")
        if len(parts) != 3 or not all(p.isdigit() for p in parts):
            return _error(E_COMMAND)
        baud, stop, parity = (int(p) for p in parts)
        if baud not in BAUDS:
            return _error(E_BAUD)
        if stop not in (0, 1):
            return _error(E_STOP)
        if parity not in (0, 1, 2):
            return _error(E_PARITY)
        self.uart = (baud, stop, parity)   # takes effect in data mode, after a power cycle
        return ["OK"]

    def _set_role(self, param: str) -> list[str]:
        if param not in ("0", "1", "2"):   # slave, master, slave-loop
            return _error(E_ROLE)
        self.role = int(param)
        return ["OK"]


def _error(code: int) -> list[str]:
    return [f"ERROR:({code:X})"]


# ---------------------------------------------------------------------- hc05://<name>
_served: dict[str, Hc05Module] = {}
_lock = threading.Lock()


def serve(module: Hc05Module, name: str) -> str:
    """Make ``hc05://<name>`` reach ``module``; returns that URL."""
    with _lock:
        _served[name] = module
    return f"hc05://{name}"


def unserve(name: str) -> None:
    with _lock:
        _served.pop(name, None)


def lookup(name: str) -> Hc05Module:
    with _lock:
        module = _served.get(name)
        names = sorted(_served)
    if module is None:
        raise LookupError(f"no simulated HC-05 named {name!r} (served: {', '.join(names) or 'none'})")
    return module

