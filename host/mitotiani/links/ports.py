"""Open a robot's byte stream from any URL pyserial accepts, with errors that say what to do."""
from __future__ import annotations

import errno as errno_codes
import socket
import sys

import serial
from serial.urlhandler import protocol_socket

from mitotiani.links.errors import PortOpenError

# A stalled radio must not hold the control loop for long; a timeout counts as a drop.
WRITE_TIMEOUT_S = 0.2


def _hint(url: str, err: int | None) -> str:
    if url.startswith("socket://"):
        return "is the simulator or robot bridge listening on that host:port?"
    if url.startswith("sim://"):
        return "is the simulated world running with a robot of that name?"
    if err == errno_codes.EACCES:
        return "permission denied: add yourself to the 'dialout' group (then log in again)"
    if err == errno_codes.EBUSY:
        return "the port is busy: close the other program that has it open"
    if sys.platform.startswith("win"):
        return "is the robot paired and is this its outgoing COM port (Bluetooth settings > More Bluetooth options > COM Ports)?"
    return "is the robot paired and bound (rfcomm bind)? see docs/links.md"


def _errno_of(exc: BaseException) -> int | None:
    # pyserial raises its SerialException from inside the OS error handler, so the
    # original errno is on the exception itself or on its context.
    for e in (exc, exc.__cause__, exc.__context__):
        code = getattr(e, "errno", None)
        if isinstance(code, int):
            return code
    return None


def open_port(url: str, baud: int, timeout_s: float | None) -> serial.SerialBase:
    """Open ``url`` at ``baud``; ``timeout_s`` = 0 gives non-blocking reads.

    Raises PortOpenError naming the URL and the likely cause. `sim://` opens only once a
    simulator is running in this process: the simulator registers that handler itself.
    """
    if not isinstance(url, str) or not url.strip():
        raise PortOpenError(f"empty port URL {url!r}: give e.g. /dev/rfcomm0, COM5 or socket://127.0.0.1:7001")
    try:
        return serial.serial_for_url(url, baudrate=baud, timeout=timeout_s, write_timeout=WRITE_TIMEOUT_S)
    except (serial.SerialException, OSError, ValueError) as exc:
        code = _errno_of(exc)
        what = "no such port" if code == errno_codes.ENOENT else "cannot open port"
        raise PortOpenError(f"{what} {url}: {_hint(url, code)} ({exc})") from exc


def close_port(port: serial.SerialBase) -> None:
    """Close without waiting: pyserial's socket:// close sleeps 0.3 s "for quick reconnects",
    which would stall a lockstep step or the whole fleet; its socket is closed directly."""
    try:
        if isinstance(port, protocol_socket.Serial) and port.is_open and port._socket is not None:
            sock, port._socket = port._socket, None
            port.is_open = False
            try:
                sock.shutdown(socket.SHUT_RDWR)
            finally:
                sock.close()
        else:
            port.close()
    except OSError:
        pass  # closing a vanished device may fail; it is gone either way


def read_available(port: serial.SerialBase, blocking: bool) -> bytes:
    """What has arrived. ``blocking``: wait up to the port's timeout for the first byte.

    Non-blocking needs a port opened with timeout 0: each read returns what is buffered.
    """
    if blocking:
        data = port.read(port.in_waiting or 1)
        if data and isinstance(port, protocol_socket.Serial):
            # pyserial's socket in_waiting says only 0 or 1: drain the rest without
            # blocking rather than one byte per call (its timeout setter is free).
            block, port.timeout = port.timeout, 0
            try:
                data += port.read(4096)
            finally:
                port.timeout = block
        return data
    data = port.read(4096)
    if len(data) < 4096:        # the usual poll: all of it in one read
        return data
    chunks = [data]
    while True:
        data = port.read(4096)
        if data:
            chunks.append(data)
        if len(data) < 4096:
            return b"".join(chunks)
