"""The simulated world: n robots, each with its firmware backend, gearmotors, encoders and
radio link, on one simulated clock.

Time advances in firmware control periods (100 Hz on the reference robot). The firmware's
PWM outputs only change at its ticks, so the plant over the coming period is fully known
once the tick has run: the world integrates it at once (exactly, in ~1 ms sub-steps), hands
the period's encoder edges to the firmware at the next tick, and reads poses at any time in
between by interpolating the sub-step path. That is one (compiled) plant step for all
robots and one C call for the whole fleet per period (sil; for pil the same calls robot by
robot, through the same interface), whatever step advance() is given.

Lockstep (default): time moves only in advance(), as fast as the machine allows, and a run
is a pure function of its seed. Real-time: advance() also sleeps so that simulated time
never runs ahead of the wall clock (times `rate`)."""
from __future__ import annotations

import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Sequence

import numpy as np

from mitotiani.robot import RobotDescription, load_robot

from . import backends
from .backends.fleet_run import FleetRun
from .backends.robot_by_robot import RobotByRobot
from .contacts import Contacts
from .fleet import RobotBuild
from .link import Link, LinkConfig
from .link.endpoint import HostEnd, register, unregister
from .plant import Plant, Slip

U32 = 0xFFFFFFFF                 # firmware clocks are uint32 µs and wrap
NO_ROBOTS, NO_SHIFT = np.zeros(0, np.intp), np.zeros((0, 2))


@dataclass(frozen=True)
class RobotStats:
    """Per-robot counters for logs: link traffic both ways and firmware ticks run."""

    name: str
    ticks: int
    to_robot: object           # link.ChannelStats
    to_host: object
    rx_overflow_bytes: int     # delivered to the MCU but refused by its full receive buffer


def _fleet_run(fws: list, duty: np.ndarray, edge_starts: np.ndarray) -> FleetRun | None:
    """The fleet call for these backends, when all of them offer the same one (sil)."""
    abis = [fw.fleet_abi() if hasattr(fw, "fleet_abi") else None for fw in fws]
    if any(a is None for a in abis) or len({id(a[1]) for a in abis}) != 1:
        return None
    return FleetRun([a[0] for a in abis], abis[0][1], duty, edge_starts, lambda i: fws[i].uart_read())


class World:
    def __init__(self, initial_poses: Sequence[Sequence[float]], *,
                 robot: RobotDescription | str | Path | None = None,
                 names: Sequence[str] | None = None,
                 backend: str = "sil", backend_options: dict | None = None,
                 robot_ids: Sequence[int] | None = None,
                 robot_keys: Sequence[bytes | None] | None = None,
                 link: LinkConfig | Sequence[LinkConfig] | None = None,
                 slip: Slip = Slip(), seed: int = 0, substep_s: float = 1e-3,
                 realtime: bool = False, rate: float = 1.0, parallel: bool | None = None,
                 builds: Sequence[RobotBuild] | None = None,
                 contacts: Contacts | None = None):
        """initial_poses: (n, 3) x, y, theta. robot: description (or its name/path) shared by
        all robots. names: robot names for sim://<name> (default robot0..). backend: "sil"
        or "pil" (its factory gets robot_id, robot=this description unless backend_options
        name one, and backend_options; PIL builds its image for the description's baud
        unless backend_options give `baud` or `elf`). robot_ids: firmware ids (default
        0..n-1). robot_keys: each firmware's MAC key (None, or no list: the test key).
        link: one LinkConfig for all or one per robot (default: the robot's baud,
        25-40 ms latency, no loss). slip: wheel slip for all. seed: every random draw.
        parallel: advance the robots' firmware from a thread pool (one thread per core);
        None (default) turns it on for two or more robots of a backend that releases the
        GIL and has no fleet call (pil). Results do not depend on it.
        builds: each robot as built (mitotiani_sim.fleet), for the plant only: the firmware
        keeps the description (default: every robot built exactly as described).
        contacts: keeps the bodies from overlapping (contacts.py), and the tyres it makes
        slide load their motors (Plant.hold); None: they pass through."""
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
        keys = list(robot_keys) if robot_keys is not None else [None] * n
        if len(keys) != n:
            raise ValueError(f"need {n} robot keys (None for the test key), got {len(keys)}")
        links = list(link) if isinstance(link, (list, tuple)) else [link or LinkConfig(baud=self.robot.link.baud)] * n
        if len(links) != n:
            raise ValueError(f"need one link config per robot ({n}), got {len(links)}")
        if rate <= 0:
            raise ValueError(f"real-time rate must be > 0, got {rate}")

        self.closed = False
        self.contacts = contacts
        self._held = False                     # the plant's wheels carry contact loads
        self.period_us = int(round(1e6 / self.robot.pid.rate_hz))
        seeds = np.random.SeedSequence(seed).spawn(n + 1)
        self.plant = Plant(self.robot, poses, slip=slip, substep_s=substep_s,
                           rng=np.random.default_rng(seeds[0]), builds=builds)
        self.links = [Link(cfg, s) for cfg, s in zip(links, seeds[1:])]
        self.lock = threading.RLock()
        self.realtime, self.rate = realtime, rate
        self.backend_name = backend
        self.backends = []
        try:
            opts = backends.fleet_options(backend, backend_options or {})
            for r, key in zip(ids, keys):
                keyed = {} if key is None else {"key": key}
                self.backends.append(backends.create(backend, robot_id=int(r), **{"robot": self.robot, **opts},
                                                     **keyed))
        except Exception:
            for fw in self.backends:
                fw.close()
            raise
        self._ends = [HostEnd(nm, lk, self.now, lambda: self.realtime) for nm, lk in zip(self.names, self.links)]
        for end in self._ends:
            end.lock = self.lock              # one lock: the world and every port
            register(end)
        self._duty = np.zeros((n, 2), dtype=np.float32)      # written in place by the firmware
        self._downs = [lk.to_robot for lk in self.links]
        self._ups = [lk.to_host for lk in self.links]
        # One tick path: the fleet call where the backends have one, else the same calls
        # made robot by robot.
        call = _fleet_run(self.backends, self._duty, self.plant.edge_starts)
        self._fleet = call or RobotByRobot(self.backends, self._duty, self.plant.edge_starts)
        self._reset_at: np.ndarray | None = None  # world µs of each firmware's reset, once there was one
        self._pending_resets: set[int] = set()
        self._t_us = 0
        self._next_tick = 0
        self._wall0: float | None = None
        self._pool = self._groups = None
        if parallel is None:
            parallel = n >= 2 and (os.cpu_count() or 1) >= 2 and call is None and all(
                getattr(fw, "releases_gil", False) for fw in self.backends)
        if parallel:
            workers = max(1, min(n, os.cpu_count() or 1))
            self._groups = [g.tolist() for g in np.array_split(np.arange(n), workers) if len(g)]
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
        self.advance_until(self._t_us + int(round(dt * 1e6)))

    def advance_until(self, t_us: int) -> None:
        """Step everything to world time t_us (µs since the start; not before now)."""
        if self.closed:
            raise RuntimeError("this world is closed")
        if t_us < self._t_us:
            raise ValueError(f"advance_until() cannot go back in time: {t_us} µs is before now ({self._t_us} µs)")
        if self.realtime and self._wall0 is None:
            self._wall0 = time.monotonic() - self.now() / self.rate   # pacing starts now
        with self.lock:
            while self._next_tick <= t_us:
                self._t_us = self._next_tick
                self._tick()
            self._t_us = t_us
        if self.realtime:
            self._pace()

    def _pace(self) -> None:
        ahead = self._wall0 + self.now() / self.rate - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)

    # ---- one firmware control period ---------------------------------------------------
    def _tick(self) -> None:
        """Each robot: the bytes its link has delivered by now into the MCU, the firmware run
        to now with the last period's edges, its duties and transmitted bytes out; then the
        plant over the next period. Robots share nothing, so the firmware of different robots
        may run in the pool (or not) with the same result."""
        self._run_firmware(self._t_us * 1e-6)
        if self._pending_resets:
            self._apply_resets()
        self._step_plant()

    def _run_firmware(self, ts: float) -> None:
        """One call for every robot (or one per thread's share of them): the fleet call,
        or its robot-by-robot form (backends/robot_by_robot.py)."""
        fleet = self._fleet
        for i, down in enumerate(self._downs):
            if down.next_arrival_s <= ts:
                fleet.deliver(i, down.receive(ts))
        if self._reset_at is None:
            fleet.clock.fill(self._t_us & U32)
        else:
            np.bitwise_and(self._t_us - self._reset_at, U32, out=fleet.clock, casting="unsafe")
        if self._pool is None:
            sent = fleet.run()
        else:                   # waits, and re-raises
            sent = sum(self._pool.map(lambda g: fleet.run(g[0], len(g)), self._groups))
        if sent or fleet.delivered:      # else nothing to count or hand on
            for i, data in fleet.collect(sent):
                self._ups[i].send(data, ts)

    def _step_plant(self) -> None:
        t0, plant = self._t_us, self.plant
        m = plant.period(self._duty, t0, self.period_us)
        if self.contacts is not None:       # bodies cannot overlap: correct the period's path
            moved = self.contacts.resolve(plant.path, plant.pose, t0 * 1e-6)
            if moved is not None or self._held:   # ... and load the motors of the tyres that slid
                plant.hold(*(moved or (NO_ROBOTS, NO_SHIFT)), self.period_us * 1e-6)
                self._held = moved is not None
        if self._reset_at is not None and m:     # to each firmware's clock
            plant.edge_rows[:, 0] -= self._reset_at[plant.edge_robots].astype(np.uint32)
        # The edges stay in the plant's buffers, where the firmware reads them by address.
        if plant.edge_starts is not self._fleet.edge_starts:   # a plant put in its place
            self._fleet.set_edge_starts(plant.edge_starts)
        self._fleet.edges_at = plant.edges_address
        self._next_tick = t0 + self.period_us

    def _apply_resets(self) -> None:
        if self._reset_at is None:
            self._reset_at = np.zeros(self.n, dtype=np.int64)
        for i in sorted(self._pending_resets):
            self.backends[i].reset()
            self._reset_at[i] = self._t_us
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
        lk, f = self.links[i], self._fleet
        return RobotStats(self.names[i], int(f.ticks[i]), lk.to_robot.stats, lk.to_host.stats,
                          f.rx_lost[i])

    # ---- life cycle --------------------------------------------------------------------
    def close(self) -> None:
        if getattr(self, "_pool", None) is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        for end in self._ends:
            unregister(end)
        self._fleet = None             # its jobs hold the firmware handles closed below
        for fw in self.backends:
            fw.close()
        self.backends = []
        self.closed = True

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
