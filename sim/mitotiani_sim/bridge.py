"""Serve a simulated world's robots over TCP, in real time, so that a host in another
process reaches robot i at `socket://127.0.0.1:<base_port + i>` exactly as it would reach a
robot through a serial-to-TCP bridge.

One thread does everything (accept, receive, advance the world to the wall clock, send),
so the world needs no locking beyond its own. A new connection to a robot's port replaces
the old one; while no host is connected, what the robot sends is lost, as over a radio
with no one listening.

    python -m mitotiani_sim.bridge --robots 4 --port 7001 [--backend pil]
"""
from __future__ import annotations

import argparse
import selectors
import socket
import threading
import time

import numpy as np

from . import backends
from .link.endpoint import HostEnd
from .world import World


class SocketBridge:
    def __init__(self, world: World, base_port: int = 7001, host: str = "127.0.0.1",
                 rate: float = 1.0, step_s: float = 0.002):
        if rate <= 0:
            raise ValueError(f"real-time rate must be > 0, got {rate}")
        self.world, self.rate, self.step_s = world, rate, step_s
        self._sel = selectors.DefaultSelector()
        self._listeners: list[socket.socket] = []
        self._clients: list[socket.socket | None] = [None] * world.n
        self._pending: list[bytes] = [b""] * world.n
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        for i in range(world.n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            port = 0 if base_port == 0 else base_port + i
            try:
                s.bind((host, port))
            except OSError as exc:
                self.close()
                raise OSError(f"cannot serve robot {world.names[i]} on {host}:{port} ({exc}); "
                              "is another simulator running? choose another --port") from exc
            s.listen(1)
            s.setblocking(False)
            self._sel.register(s, selectors.EVENT_READ, ("listen", i))
            self._listeners.append(s)
        self.host = host

    @property
    def ports(self) -> list[int]:
        return [s.getsockname()[1] for s in self._listeners]

    def urls(self) -> list[str]:
        return [f"socket://{self.host}:{p}" for p in self.ports]

    def _end(self, i: int) -> HostEnd:
        return self.world._ends[i]

    def _drop_client(self, i: int) -> None:
        c = self._clients[i]
        if c is not None:
            self._sel.unregister(c)
            c.close()
        self._clients[i] = None
        self._pending[i] = b""

    def _poll_sockets(self, timeout: float) -> None:
        for key, _ in self._sel.select(timeout):
            kind, i = key.data
            if kind == "listen":
                conn, _ = key.fileobj.accept()
                conn.setblocking(False)
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                self._drop_client(i)
                self._clients[i] = conn
                self._sel.register(conn, selectors.EVENT_READ, ("client", i))
                self._end(i).reset_input()          # nothing from before the host was there
            else:
                try:
                    data = key.fileobj.recv(4096)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    data = b""
                if data:
                    self._end(i).write(data)
                else:
                    self._drop_client(i)

    def _forward(self) -> None:
        for i, c in enumerate(self._clients):
            data = self._end(i).read(1 << 16)
            if c is None:
                continue
            data = self._pending[i] + data
            if not data:
                continue
            try:
                sent = c.send(data)
            except (BlockingIOError, InterruptedError):
                sent = 0
            except OSError:
                self._drop_client(i)
                continue
            self._pending[i] = data[sent:]

    def serve(self, duration_s: float | None = None) -> None:
        """Run the world in real time until stop() (or for duration_s simulated seconds)."""
        world = self.world
        wall0, sim0 = time.monotonic(), world.now()
        while not self._stop.is_set():
            if duration_s is not None and world.now() - sim0 >= duration_s:
                break
            self._poll_sockets(self.step_s / self.rate)
            target = sim0 + (time.monotonic() - wall0) * self.rate
            if duration_s is not None:
                target = min(target, sim0 + duration_s)
            if target > world.now():
                world.advance(target - world.now())
            self._forward()

    def start(self) -> SocketBridge:
        self._thread = threading.Thread(target=self.serve, name="mitotiani-sim-bridge", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        self.close()

    def close(self) -> None:
        for i in range(len(self._clients)):
            self._drop_client(i)
        for s in self._listeners:
            try:
                self._sel.unregister(s)
            except (KeyError, ValueError):
                pass
            s.close()
        self._listeners = []


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Serve simulated robots on TCP ports, in real time.")
    ap.add_argument("--robots", type=int, default=4, help="number of robots (default 4)")
    ap.add_argument("--port", type=int, default=7001, help="TCP port of robot 0; robot i is port + i")
    ap.add_argument("--robot", default="mitotiani_v1", help="robot description name or .toml path")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rate", type=float, default=1.0, help="simulated seconds per wall second")
    ap.add_argument("--backend", choices=backends.available(), default="sil",
                    help="firmware backend: sil (the core as a host library, default) or pil "
                         "(the AVR image on simavr; keep --robots small, about 2 keep up in real time here)")
    a = ap.parse_args(argv)
    if not 1 <= a.robots <= 200:
        ap.error(f"--robots must be within 1..200, got {a.robots}")
    angles = 2 * np.pi * np.arange(a.robots) / a.robots
    poses = np.column_stack([0.5 * np.cos(angles), 0.5 * np.sin(angles), angles])
    with World(poses, robot=a.robot, seed=a.seed, backend=a.backend) as world:
        bridge = SocketBridge(world, a.port, rate=a.rate)
        for name, url in zip(world.names, bridge.urls()):
            print(f"{name}: {url}", flush=True)
        try:
            bridge.serve()
        except KeyboardInterrupt:
            pass
        finally:
            bridge.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
