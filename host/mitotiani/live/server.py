"""The live page's server: uvicorn in its own thread with its own asyncio loop, so that the
run loop never waits for a page; it binds its socket itself, so a busy port fails at once
in the caller's thread with a clear message."""
from __future__ import annotations

import ipaddress
import secrets
import socket
import threading
import time

import uvicorn

from mitotiani.live import DEFAULT_HOST, DEFAULT_PORT
from mitotiani.live.app import PUSH_HZ, live_app
from mitotiani.live.hold import OperatorHold
from mitotiani.live.state import LiveState

_LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")


def _is_wildcard(host: str) -> bool:
    return host in ("", "0.0.0.0", "::")


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _url_host(host: str) -> str:
    if _is_wildcard(host):
        return "127.0.0.1"
    return f"[{host}]" if ":" in host else host


class LiveServer:
    """Serves the page of `state` on http://host:port/<token>/ until `stop()`."""

    def __init__(self, state: LiveState, hold: OperatorHold, *, host: str = DEFAULT_HOST,
                 port: int = DEFAULT_PORT, token: str | None = None, push_hz: float = PUSH_HZ):
        self.token = token or secrets.token_urlsafe(24)
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        try:
            self._sock = socket.create_server((host, port), family=family)
        except OSError as exc:
            raise OSError(exc.errno, f"live page: cannot listen on {host}:{port} ({exc.strerror}); "
                          "choose another with --live-port (0: any free port)") from exc
        self.host, self.port = host, self._sock.getsockname()[1]
        if _is_wildcard(host):
            origins = None
        elif _is_loopback(host):
            origins = frozenset(f"http://{h}:{self.port}" for h in _LOOPBACK_NAMES)
        else:
            origins = frozenset({f"http://{_url_host(host)}:{self.port}"})
        app = live_app(state, hold, self.token, origins=origins, push_hz=push_hz)
        config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off",
                                ws="websockets-sansio", timeout_graceful_shutdown=1)
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [self._sock]},
                                        name="mitotiani-live", daemon=True)

    @property
    def url(self) -> str:
        return f"http://{_url_host(self.host)}:{self.port}/{self.token}/"

    def start(self, timeout_s: float = 10.0) -> LiveServer:
        self._thread.start()
        deadline = time.monotonic() + timeout_s
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise RuntimeError(f"live page: the server did not start on {self.host}:{self.port}")
            time.sleep(0.01)
        return self

    def stop(self) -> None:
        self._server.should_exit = True
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        self._sock.close()

    def __enter__(self) -> LiveServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
