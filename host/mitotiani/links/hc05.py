"""Configure an HC-05 in AT mode over any pyserial port, and read its settings back.

The same code talks to a module on a USB-serial adapter and to the simulator's model of
one: it takes an open port object (`links.ports.open_port`). docs/links.md lists the
firmware differences handled here.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from collections.abc import Callable

import serial

from mitotiani.links.at_lines import AtAnswer, AtLineReader, parse_answer
from mitotiani.links.errors import LinkError

AT_BAUD = 38400          # full AT mode (button / KEY high at power-up), whatever the data baud
ROLE_SLAVE = 0           # the robot waits for the host to connect

# The datasheet's error table (HC-03/05 AT command set); codes are hex on the wire.
ERROR_MEANINGS = {
    0x0: "AT command error: unknown command or malformed line",
    0x1: "default result",
    0x2: "PSKEY write error (the module's settings flash)",
    0x3: "device name too long (more than 32 bytes)",
    0x4: "no device name given",
    0x5: "Bluetooth address: NAP too long",
    0x6: "Bluetooth address: UAP too long",
    0x7: "Bluetooth address: LAP too long",
    0x8: "no PIO number mask",
    0x9: "no PIO number",
    0xA: "no Bluetooth devices",
    0xB: "too many devices",
    0xC: "no inquiry access code",
    0xD: "inquiry access code too long",
    0xE: "invalid inquiry access code",
    0xF: "pass key (PIN) is empty",
    0x10: "pass key (PIN) too long (more than 16 bytes)",
    0x11: "invalid module role",
    0x12: "invalid baud rate",
    0x13: "invalid stop bit",
    0x14: "invalid parity bit",
    0x15: "authentication device is not in the pair list",
    0x16: "SPP library not initialised",
    0x17: "SPP library initialised twice",
    0x18: "invalid inquiry mode",
    0x19: "inquiry time too long",
    0x1A: "no Bluetooth address",
    0x1B: "invalid safe mode",
    0x1C: "invalid encryption mode",
    # Not in the 2.0 datasheet: 3.0-20170601 answers it to a parameter in the wrong form.
    0x1D: "parameter in the wrong form (3.0 firmware: e.g. a PIN without quotes)",
}


def error_meaning(code: int) -> str:
    return ERROR_MEANINGS.get(code, "not in the HC-05 datasheet's error table")


class AtNoAnswer(LinkError):
    """The module did not answer an AT command (not in AT mode, wrong baud, no module)."""


class AtCommandError(LinkError):
    """The module answered ERROR:(n) or FAIL."""

    def __init__(self, message: str, command: str, code: int | None):
        super().__init__(message)
        self.command = command
        self.code = code


class ReadBackMismatch(LinkError):
    """A setting read back differs from the one written; ``settings`` names which."""

    def __init__(self, message: str, settings: list[str]):
        super().__init__(message)
        self.settings = settings


@dataclass(frozen=True)
class RadioSetup:
    """What to write: the name, the PIN, the data-mode baud (8N1), the role."""
    name: str
    pin: str
    baud: int
    role: int = ROLE_SLAVE


@dataclass(frozen=True)
class RadioReadBack:
    version: str
    name: str
    pin: str
    uart: tuple[int, int, int]    # baud, stop bits (0 = one), parity (0 = none)
    role: int


class AtSession:
    """Commands and their answers on an open port (`AT_BAUD`, short read timeout)."""

    def __init__(self, port: serial.SerialBase, url: str, timeout_s: float = 1.0,
                 clock: Callable[[], float] = time.monotonic):
        self.port, self.url, self.timeout_s, self.clock = port, url, timeout_s, clock
        self._reader = AtLineReader()

    def command(self, line: str) -> list[AtAnswer]:
        """Send ``line`` (CRLF added); return the value lines before OK.

        Raises AtCommandError for ERROR:(n) / FAIL, AtNoAnswer when nothing ends the answer.
        """
        try:
            self.port.write(line.encode("ascii") + b"\r\n")
        except (serial.SerialException, OSError) as exc:
            raise AtNoAnswer(f"{self.url}: cannot send {line}: {exc} (adapter unplugged?)") from exc
        values: list[AtAnswer] = []
        noise = 0
        deadline = self.clock() + self.timeout_s
        while self.clock() < deadline:
            try:
                data = self.port.read(self.port.in_waiting or 1)
            except (serial.SerialException, OSError) as exc:
                raise AtNoAnswer(f"{self.url}: reading the answer to {line} failed: {exc} "
                                 "(adapter unplugged?)") from exc
            for text in self._reader.feed(data):
                answer = parse_answer(text)
                if answer.kind == "ok":
                    return values
                if answer.final:
                    raise self._refused(line, answer)
                if answer.kind == "value":
                    values.append(answer)
                elif text != line:   # a module echoing the command is harmless
                    noise += len(text)
        noise += len(self._reader.pending)
        raise AtNoAnswer(self._silence(line, noise))

    def query(self, line: str, key: str) -> str:
        """The value of ``+KEY:value`` in the answer to ``line`` (e.g. AT+NAME?, NAME)."""
        for answer in self.command(line):
            if answer.key == key:
                return answer.value
        raise AtNoAnswer(f"{self.url}: {line} was answered OK without +{key}:<value>")

    def _refused(self, line: str, answer: AtAnswer) -> AtCommandError:
        if answer.kind == "fail":
            return AtCommandError(f"{self.url}: the module answered FAIL to {line}", line, None)
        return AtCommandError(f"{self.url}: the module answered {answer.text} to {line}: "
                              f"{error_meaning(answer.code)}", line, answer.code)

    def _silence(self, line: str, noise: int) -> str:
        where = (f"{self.url} gave no answer to {line} within {self.timeout_s:g} s at "
                 f"{self.port.baudrate} baud")
        if noise:
            where += f" (only {noise} bytes of noise: a baud mismatch)"
        if line == "AT":
            return (f"{where}: the HC-05 is not in AT mode (hold its button, or pull KEY/EN "
                    f"high, while powering it up: the LED then blinks slowly, about every 2 s), "
                    f"or the port's baud is wrong (full AT mode talks at {AT_BAUD}), or the "
                    f"module's RXD/TXD are not wired to the adapter's TXD/RXD")
        if line == "AT+NAME?":
            return (f"{where}: firmware 2.0-20100601 answers AT+NAME? only while the button is "
                    f"held down (KEY high): hold it and run again")
        return f"{where}: the module stopped answering; power-cycle it into AT mode and retry"


def _pin_forms(version: str, pin: str) -> list[str]:
    """AT+PSWD lines to try, the likely one first: 3.0 firmware and later want the PIN
    quoted (ERROR:(1D) otherwise), 2.0-20100601 and older take it bare."""
    quoted, bare = f'AT+PSWD="{pin}"', f"AT+PSWD={pin}"
    try:
        major = int(version.split(".", 1)[0])
    except ValueError:
        major = 0
    return [quoted, bare] if major >= 3 else [bare, quoted]


def setup_lines(setup: RadioSetup) -> list[str]:
    """The lines `configure` writes for a 2.0-20100601 module, for --dry-run."""
    return ["AT", "AT+VERSION?", f"AT+NAME={setup.name}", _pin_forms("2.0-20100601", setup.pin)[0],
            f"AT+UART={setup.baud},0,0", f"AT+ROLE={setup.role}",
            "AT+NAME?", "AT+PSWD?", "AT+UART?", "AT+ROLE?"]


def check_at_mode(session: AtSession) -> None:
    """`AT` -> OK. A stray byte left in the module's buffer can make the first command fail,
    so an ERROR is retried once."""
    session.port.reset_input_buffer()
    try:
        session.command("AT")
    except AtCommandError:
        session.command("AT")


# Answers that mean "not in this form"; anything else (a flash write error) is not retried.
_FORM_ERRORS = (0x0, 0x1D)


def _set_pin(session: AtSession, version: str, pin: str) -> None:
    first, second = _pin_forms(version, pin)
    try:
        session.command(first)
    except AtCommandError as exc:
        if exc.code not in _FORM_ERRORS:
            raise
        session.command(second)   # the other firmware family's form


def read_back(session: AtSession) -> RadioReadBack:
    version = session.query("AT+VERSION?", "VERSION")
    name = session.query("AT+NAME?", "NAME")
    try:
        pin_answer = session.command("AT+PSWD?")
    except AtCommandError as exc:
        if exc.code != 0:
            raise
        pin_answer = session.command("AT+PIN?")   # firmwares that renamed the query
    # +PIN:"4827" quotes the PIN; +PSWD: shows it as stored, so stray quotes count as a mismatch
    pins = [a.value.strip('"') if a.key == "PIN" else a.value
            for a in pin_answer if a.key in ("PSWD", "PIN")]
    if not pins:
        raise AtNoAnswer(f"{session.url}: the PIN query was answered without +PSWD:/+PIN:")
    uart = session.query("AT+UART?", "UART")
    role = session.query("AT+ROLE?", "ROLE")
    try:
        baud, stop, parity = (int(v) for v in uart.split(","))
        role_n = int(role)
    except ValueError as exc:
        raise AtNoAnswer(f"{session.url}: cannot read +UART:{uart} / +ROLE:{role} ({exc})") from None
    return RadioReadBack(version, name, pins[0], (baud, stop, parity), role_n)


def mismatches(setup: RadioSetup, got: RadioReadBack) -> dict[str, str]:
    """{setting: what differs} for every setting that did not read back as written."""
    wanted = {"name": setup.name, "PIN": setup.pin, "UART": (setup.baud, 0, 0), "role": setup.role}
    have = {"name": got.name, "PIN": got.pin, "UART": got.uart, "role": got.role}
    return {k: f"{k} reads back {have[k]!r}, expected {v!r}" for k, v in wanted.items() if have[k] != v}


def configure(session: AtSession, setup: RadioSetup) -> RadioReadBack:
    """Check AT mode, write every setting, read them back; raise on any difference."""
    check_at_mode(session)
    version = session.query("AT+VERSION?", "VERSION")
    session.command(f"AT+NAME={setup.name}")
    _set_pin(session, version, setup.pin)
    session.command(f"AT+UART={setup.baud},0,0")
    session.command(f"AT+ROLE={setup.role}")
    got = read_back(session)
    wrong = mismatches(setup, got)
    if wrong:
        raise ReadBackMismatch(f"{session.url}: the module did not keep what was written: "
                               f"{'; '.join(wrong.values())}", list(wrong))
    return got
