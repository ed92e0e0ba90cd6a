"""A simulated robot as a serial device: a pseudo-terminal (/dev/pts/N) relayed to the TCP
port of a robot served by the simulator's socket bridge (`python -m mitotiani_sim.bridge`),
so that tools that only open device paths (pyserial with a path, picocom, the host with
`--port /dev/pts/N`) reach an emulated AVR or SIL robot as they would /dev/rfcomm0.

    python -m mitotiani_sim.pil.pty_relay socket://127.0.0.1:7001 [socket://127.0.0.1:7002 ...]

The pty is raw (no echo, no line editing, no CR/LF translation): every byte passes as is.
Its slave side is kept open here, so a host may close and reopen it at will."""
from __future__ import annotations

import argparse
import errno
import os
import selectors
import socket
import threading
import tty
from urllib.parse import urlsplit


def parse_socket_url(url: str) -> tuple[str, int]:
    parts = urlsplit(url)
    if parts.scheme != "socket" or not parts.hostname or parts.port is None:
        raise ValueError(f"expected socket://<host>:<port>, got {url!r}")
    return parts.hostname, parts.port


class PtyRelay:
    """One robot: /dev/pts/N <-> socket://host:port, pumped by a thread."""

    def __init__(self, url: str, connect_timeout_s: float = 5.0):
        host, port = parse_socket_url(url)
        try:
            self._sock = socket.create_connection((host, port), timeout=connect_timeout_s)
        except OSError as exc:
            raise ConnectionError(f"cannot reach {url} ({exc}); start the simulator's bridge first: "
                                  "python -m mitotiani_sim.bridge") from exc
        self._sock.setblocking(False)
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.url = url
        self.path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _pump(self) -> None:
        sel = selectors.DefaultSelector()
        sel.register(self._master, selectors.EVENT_READ, "pty")
        sel.register(self._sock, selectors.EVENT_READ, "sock")
        to_sock, to_pty = b"", b""
        while not self._stop.is_set():
            for key, _ in sel.select(0.05):
                try:
                    if key.data == "pty":
                        to_sock += os.read(self._master, 4096)
                    else:
                        data = self._sock.recv(4096)
                        if not data:            # the bridge went away
                            self._stop.set()
                        to_pty += data
                except (BlockingIOError, InterruptedError):
                    pass
                except OSError as exc:
                    if exc.errno != errno.EIO:  # EIO: no one has the pty open right now
                        raise
            if to_sock:
                try:
                    to_sock = to_sock[self._sock.send(to_sock):]
                except (BlockingIOError, InterruptedError):
                    pass
            if to_pty:
                try:
                    to_pty = to_pty[os.write(self._master, to_pty):]
                except (BlockingIOError, InterruptedError):
                    pass
        sel.close()

    def start(self) -> PtyRelay:
        self._thread = threading.Thread(target=self._pump, name=f"pty-relay {self.path}", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        self._sock.close()

    def __enter__(self) -> PtyRelay:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Relay simulated robots' TCP ports to pseudo-terminals.")
    ap.add_argument("urls", nargs="+", metavar="socket://HOST:PORT", help="robot ports of the socket bridge")
    args = ap.parse_args(argv)
    try:
        relays = [PtyRelay(u).start() for u in args.urls]
    except (ValueError, ConnectionError) as exc:
        ap.error(str(exc))
    for r in relays:
        print(f"{r.url}: {r.path}", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        for r in relays:
            r.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
