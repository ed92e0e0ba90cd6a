"""The simulated world: n robots, each with its firmware backend, gearmotors, encoders and
radio link, on one simulated clock.

Time advances in firmware control periods (100 Hz on the reference robot). The firmware's
PWM outputs only change at its ticks, so the plant over the coming period is fully known
once the tick has run: the world integrates it at once (exactly, in ~1 ms sub-steps), hands
the period's encoder edges to the firmware at the next tick, and reads poses at any time in
between by interpolating the sub-step path. That is one (compiled) plant step for all
robots and three C calls per robot per period, whatever step advance() is given.

Lockstep (default): time moves only in advance(), as fast as the machine allows, and a run
is a pure function of its seed. Real-time: advance() also sleeps so that simulated time
never runs ahead of the wall clock (times `rate`)."""
from __future__ import annotations

import ctypes
import os
import threading
from concurrent.futures import ThreadPoolExecutor
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from mitotiani.robot import RobotDescription, load_robot

from . import backends
from .link import Link, LinkConfig
from .link.endpoint import HostEnd, register, unregister
from .plant import EDGE_DTYPE, Plant, Slip


@dataclass(frozen=True)
class RobotStats:
    """Per-robot counters for logs: link traffic both ways and firmware ticks run."""

    name: str
    ticks: int
    to_robot: object           # link.ChannelStats
    to_host: object
    rx_overflow_bytes: int     # delivered to the MCU but refused by its full receive buffer


class World:
    def __init__(self, initial_poses: Sequence[Sequence[float]], *,
                 robot: RobotDescription | str | Path | None = None,
                 names: Sequence[str] | None = None,
                 backend: str = "sil", backend_options: dict | None = None,
                 robot_ids: Sequence[int] | None = None,
                 link: LinkConfig | Sequence[LinkConfig] | None = None,
                 slip: Slip = Slip(), seed: int = 0, substep_s: float = 1e-3,
                 realtime: bool = False, rate: float = 1.0, parallel: bool | None = None):
        """initial_poses: (n, 3) x, y, theta. robot: description (or its name/path) shared by
        all robots. names: robot names for sim://<name> (default robot0..). backend: "sil"
        or "pil" (its factory gets robot_id, robot=this description unless backend_options
        name one, and backend_options; PIL builds its image for the description's baud
        unless backend_options give `baud` or `elf`). robot_ids: firmware ids (default
        0..n-1). link: one LinkConfig for all or one per robot (default: the robot's baud,
        25-40 ms latency, no loss). slip: wheel slip for all. seed: every random draw.
        parallel: advance the robots' firmware from a thread pool (one thread per core);
        None (default) turns it on for two or more robots of a backend that releases the
        GIL and has no raw C ABI for the serial loop (pil). Results do not depend on it."""
        self.robot = robot if isinstance(robot, RobotDescription) else load_robot(robot or "mitotiani_v1")
        poses = np.asarray(initial_poses, dtype=float)
        if poses.ndim != 2 or poses.shape[1] != 3 or len(poses) == 0:
            raise ValueError(f"initial poses must be an (n, 3) array of x, y, theta with n >= 1; got shape {poses.shape}")
        n = self.n = len(poses)
        self.names = list(names) if names is not None else [f"robot{i}" for i in range(n)]
        if len(self.names) != n or len(set(self.names)) != n or not all(
                isinstance(s, str) and s and "/" not in s and "?" not in s for s in self.names):
            raise ValueError(f"need {n} distinct robot names without '/' or '?', got {self.names!r}")
        ids = list(robot_ids) if robot_ids is not None else list(range(n))
        if len(ids) != n:
            raise ValueError(f"need {n} robot ids, got {len(ids)}")
        links = list(link) if isinstance(link, (list, tuple)) else [link or LinkConfig(baud=self.robot.link.baud)] * n
        if len(links) != n:
            raise ValueError(f"need one link config per robot ({n}), got {len(links)}")
        if rate <= 0:
            raise ValueError(f"real-time rate must be > 0, got {rate}")

        self.closed = False
        self.period_us = int(round(1e6 / self.robot.pid.rate_hz))
        seeds = np.random.SeedSequence(seed).spawn(n + 1)
        self.plant = Plant(self.robot, poses, slip=slip, substep_s=substep_s,
                           rng=np.random.default_rng(seeds[0]))
        self.links = [Link(cfg, s) for cfg, s in zip(links, seeds[1:])]
        self.lock = threading.RLock()
        self.realtime, self.rate = realtime, rate
        opts = backend_options or {}
        self.backend_name = backend
        self.backends = []
        try:
            for r in ids:
                self.backends.append(backends.create(backend, robot_id=int(r), **{"robot": self.robot, **opts}))
        except Exception:
            for fw in self.backends:
                fw.close()
            raise
        self._ends = [HostEnd(nm, lk, self.now, lambda: self.realtime) for nm, lk in zip(self.names, self.links)]
        for end in self._ends:
            end.lock = self.lock              # one lock: the world and every port
            register(end)
        self._duty = np.zeros((n, 2), dtype=np.float32)      # written in place by the firmware
        # Per robot, what the period loop touches; backends whose c_abi() gives their raw
        # calls (sil) are called through them, writing duties straight into self._duty.
        base = self._duty.ctypes.data
        self._robots = []
        for i, (fw, lk) in enumerate(zip(self.backends, self.links)):
            abi = (fw.c_abi() if hasattr(fw, "c_abi") else None) or (None,) * 6
            self._robots.append((lk.to_robot, lk.to_host, fw, *abi, base + 8 * i, base + 8 * i + 4))
        self._reset_at = np.zeros(n, dtype=np.int64)       # world µs of each firmware's reset
        self._reset_at_us = [0] * n
        self._any_reset = False            # has any firmware been reset (clocks differ)?
        self._robot_starts = np.arange(n + 1)
        self._raw = any(r[3] is not None for r in self._robots)
        self._pending_resets: set[int] = set()
        self._ticks = [0] * n
        self._rx_lost = [0] * n
        self._t_us = 0
        self._next_tick = 0
        self._edges = np.zeros(0, EDGE_DTYPE)
        self._wall0: float | None = None
        self._pool = self._groups = None
        if parallel is None:
            parallel = n >= 2 and (os.cpu_count() or 1) >= 2 and all(
                getattr(fw, "releases_gil", False) and self._robots[i][3] is None
                for i, fw in enumerate(self.backends))
        if parallel:
            workers = max(1, min(n, os.cpu_count() or 1))
            self._groups = [g.tolist() for g in np.array_split(np.arange(n), workers)]
            self._pool = ThreadPoolExecutor(workers, thread_name_prefix="mitotiani-fw")
        self._step_plant()

    # ---- clock -------------------------------------------------------------------------
    def now(self) -> float:
        """Simulated seconds since the world started."""
        return self._t_us * 1e-6

    @property
    def parallel(self) -> bool:
        """Whether the robots' firmware is advanced from a thread pool."""
        return self._pool is not None

    @property
    def t_us(self) -> int:
        return self._t_us

    def advance(self, dt: float) -> None:
        """Step everything by dt simulated seconds (rounded to whole µs)."""
        if not dt >= 0:
            raise ValueError(f"advance() needs dt >= 0 seconds, got {dt!r}")
        if self.closed:
            raise RuntimeError("this world is closed")
        target = self._t_us + int(round(dt * 1e6))
        if self.realtime and self._wall0 is None:
            self._wall0 = time.monotonic() - self.now() / self.rate   # pacing starts now
        with self.lock:
            while self._next_tick <= target:
                self._t_us = self._next_tick
                self._tick()
            self._t_us = target
        if self.realtime:
            self._pace()

    def _pace(self) -> None:
        ahead = self._wall0 + self.now() / self.rate - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)

    # ---- one firmware control period ---------------------------------------------------
    def _tick(self) -> None:
        if self._pool is not None:
            self._tick_parallel()
        else:
            self._tick_serial()
        if self._pending_resets:
            self._apply_resets()
        self._step_plant()

    def _tick_serial(self) -> None:
        t = self._t_us
        ts = t * 1e-6
        edges_at, bounds = self._edges_addr, self._bounds
        ticks, resets = self._ticks, self._reset_at_us
        for i, (down, up, fw, h, advance, outputs, read, rx, cap, duty_l, duty_r) in enumerate(self._robots):
            if down._queue and down.next_arrival() <= ts:
                data = down.receive(ts)
                # What the MCU's receive buffer cannot take is lost, as on the MCU.
                self._rx_lost[i] += len(data) - fw.uart_write(data)
            t_fw = (t - resets[i]) & 0xFFFFFFFF
            first, n_edges = bounds[i], bounds[i + 1] - bounds[i]
            if h is not None:          # raw C ABI: three calls, no Python wrappers
                ticks[i] += advance(h, t_fw, edges_at + 8 * first if n_edges else None, n_edges)
                outputs(h, duty_l, duty_r)
                got = read(h, rx, cap)
                if not got:
                    continue
                out = ctypes.string_at(rx, got) + (fw.uart_read() if got == cap else b"")
            else:
                ticks[i] += fw.advance(t_fw, self._edges[first:first + n_edges])
                self._duty[i] = fw.outputs()
                out = fw.uart_read()
            if out:
                up.send(out, ts)

    def _tick_parallel(self) -> None:
        """The same calls per robot as _tick_serial, in the same order for each robot; only
        the advances of different robots overlap. Every link and firmware is touched by one
        thread at a time, so the run is the same as the serial one."""
        t = self._t_us
        ts = t * 1e-6
        for i, (down, _, fw, *_rest) in enumerate(self._robots):
            if down._queue and down.next_arrival() <= ts:
                data = down.receive(ts)
                self._rx_lost[i] += len(data) - fw.uart_write(data)
        bounds, resets, edges = self._bounds, self._reset_at_us, self._edges

        def advance_group(group: list[int]) -> list[int]:
            return [self._robots[i][2].advance((t - resets[i]) & 0xFFFFFFFF, edges[bounds[i]:bounds[i + 1]])
                    for i in group]

        for group, ticks in zip(self._groups, self._pool.map(advance_group, self._groups)):
            for i, k in zip(group, ticks):
                self._ticks[i] += k
        for i, (_, up, fw, *_rest) in enumerate(self._robots):
            self._duty[i] = fw.outputs()
            out = fw.uart_read()
            if out:
                up.send(out, ts)

    def _step_plant(self) -> None:
        t0 = self._t_us
        edges, robot = self.plant.step(self._duty, t0, self.period_us)
        if self._any_reset and len(edges):
            edges["t_us"] -= self._reset_at[robot].astype(np.uint32)   # to each firmware's clock
        self._edges = edges
        self._edges_addr = edges.ctypes.data if self._raw else 0
        self._bounds = robot.searchsorted(self._robot_starts).tolist()
        self._next_tick = t0 + self.period_us

    def _apply_resets(self) -> None:
        for i in sorted(self._pending_resets):
            self.backends[i].reset()
            self._reset_at[i] = self._t_us
            self._reset_at_us[i] = self._t_us
            self._any_reset = True
            self._duty[i] = 0.0
            self.plant.rezero_encoders(i)
        self._pending_resets.clear()

    def reset_robot(self, i: int) -> None:
        """Power-cycle robot i's firmware at the next control tick (motors off until a new
        handshake)."""
        if not 0 <= i < self.n:
            raise IndexError(f"robot index {i} out of range 0..{self.n - 1}")
        self._pending_resets.add(i)

    # ---- what the world looks like now -------------------------------------------------
    def poses(self) -> np.ndarray:
        """True poses (n, 3): x, y [m], theta [rad] in (-pi, pi]."""
        return self.plant.pose_at(self._t_us)

    def wheel_speeds(self) -> np.ndarray:
        """True wheel speeds (n, 2) [rad/s] at the wheels: left, right."""
        return self.plant.state_at(self._t_us)[1]

    def wheel_angles(self) -> np.ndarray:
        """True wheel angles (n, 2) [rad] since the start (the encoders' ground truth)."""
        return self.plant.state_at(self._t_us)[2]

    def duties(self) -> np.ndarray:
        """The signed PWM duties (n, 2) the firmware is applying."""
        return self._duty.astype(float)

    def port_url(self, i: int) -> str:
        """pyserial URL of robot i for this process: sim://<name>."""
        return f"sim://{self.names[i]}"

    def stats(self, i: int) -> RobotStats:
        lk = self.links[i]
        return RobotStats(self.names[i], int(self._ticks[i]), lk.to_robot.stats, lk.to_host.stats,
                          self._rx_lost[i])

    # ---- life cycle --------------------------------------------------------------------
    def close(self) -> None:
        if getattr(self, "_pool", None) is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        for end in self._ends:
            unregister(end)
        self._robots = []              # holds raw firmware handles: never use them after this
        for fw in self.backends:
            fw.close()
        self.backends = []
        self.closed = True

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
