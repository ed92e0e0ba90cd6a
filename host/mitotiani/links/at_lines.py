"""The HC-05's AT answers: bytes split into lines, and each line read as what it says.

Modules differ in how they end a line (CRLF as documented, a bare LF or CR, LFCR) and some
pad their answers with spaces, so any run of CR/LF ends a line and surrounding whitespace
is dropped. Bytes arrive in arbitrary chunks; a line is complete only at its line end.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

# ERROR:(1D) as documented; "ERROR: (1D)" and "ERROR(1D)" are seen too. Codes are hex.
_ERROR = re.compile(r"ERROR\s*:?\s*\(\s*([0-9A-Fa-f]+)\s*\)")
# +NAME:r1, +UART:38400,0,0; a few firmwares drop the "+" or pad around the colon.
_VALUE = re.compile(r"\+?([A-Z]+)\s*:\s?(.*)")


@dataclass(frozen=True)
class AtAnswer:
    """One line of an answer: ``kind`` is "ok", "fail", "error" (``code`` set), "value"
    (``key``/``value`` set, e.g. NAME / r1) or "other" (``text`` as received)."""
    kind: str
    text: str
    key: str | None = None
    value: str | None = None
    code: int | None = None

    @property
    def final(self) -> bool:
        """Does this line end the answer to a command?"""
        return self.kind in ("ok", "fail", "error")


def parse_answer(line: str) -> AtAnswer:
    text = line.strip()
    if text == "OK":
        return AtAnswer("ok", text)
    if text == "FAIL":
        return AtAnswer("fail", text)
    error = _ERROR.fullmatch(text)
    if error:
        return AtAnswer("error", text, code=int(error.group(1), 16))
    value = _VALUE.fullmatch(text)
    if value:
        return AtAnswer("value", text, key=value.group(1), value=value.group(2).strip())
    return AtAnswer("other", text)


class AtLineReader:
    """Feed bytes as they arrive; get back the complete, non-empty, stripped lines."""

    def __init__(self) -> None:
        self._pending = bytearray()

    def feed(self, data: bytes) -> list[str]:
        self._pending += data
        *lines, rest = re.split(rb"[\r\n]+", bytes(self._pending))
        self._pending = bytearray(rest)
        # latin-1 never fails: line noise from a wrong baud stays visible as garbage
        return [t for t in (raw.decode("latin-1").strip() for raw in lines) if t]

    @property
    def pending(self) -> bytes:
        """Bytes received after the last line end (a line still arriving, or noise)."""
        return bytes(self._pending)
