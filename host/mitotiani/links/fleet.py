"""Many robot links driven together: connect all, configure all, one call per control step."""
from __future__ import annotations

import logging
import queue
from concurrent.futures import ThreadPoolExecutor
import time
from typing import Protocol
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from mitotiani import protocol
from mitotiani.links.config_message import config_from_robot
from mitotiani.links.errors import (FingerprintMismatch, LinkError, LinkNotReady, PortShared,
                                    RobotIdMismatch)
from mitotiani.links.link_status import LinkStatus
from mitotiani.links.robot_link import Clock, RobotLink
from mitotiani.links.settings import LinkSettings
from mitotiani.links.state import LinkState, StateChange
from mitotiani.robot import RobotDescription

log = logging.getLogger(__name__)

# Valid setpoint range per column (left, right), from the schema: checked for the whole
# fleet before anything is sent, so a bad row never leaves half the robots commanded.
_WHEELS = protocol.Setpoint.FIELDS[:2]  # left, right (then the mac the link writes)
_SETPOINT_LO = np.array([f.min for f in _WHEELS])
_SETPOINT_HI = np.array([f.max for f in _WHEELS])
(_LEFT_LO, _RIGHT_LO), (_LEFT_HI, _RIGHT_HI) = _SETPOINT_LO.tolist(), _SETPOINT_HI.tolist()


class RobotLike(Protocol):
    """A fleet entry: links.fleet_config.RobotEntry or runner.config.RobotConfig."""
    name: str
    port: str
    marker_id: int | None          # also the robot id flashed in its firmware
    description: RobotDescription


def _robot_id(robot: RobotLike) -> int | None:
    """The firmware id the config binds to a robot: its marker id (one byte on the wire)."""
    marker = getattr(robot, "marker_id", None)
    return marker if marker is not None and 0 <= marker <= 255 else None


def _key_args(robot: RobotLike) -> dict:
    """RobotLink's key= and key_source= for a robot with a key (config [[robots]] key);
    none (the public test key) for one without."""
    where = getattr(robot, "key", None)
    return {} if where is None else {"key": where.load(), "key_source": str(where)}


def _warn_test_keys(robots: Sequence[RobotLike]) -> None:
    """Once per fleet: real robots on the public test key can be driven by anyone in radio range."""
    bare = [r.name for r in robots if getattr(r, "key", None) is None and not r.port.startswith("sim://")]
    if bare:
        log.warning("robot(s) %s have no key: their links use the public test key, so anyone "
                    "paired with their radio can drive them; make keys with `mitotiani keys new "
                    "NAME`, flash them (mitotiani flash --key) and set key = in [[robots]] "
                    "(docs/keys.md)", ", ".join(bare))


class FleetError(LinkError):
    """One or more robots failed; ``failures`` maps robot name to its error."""

    def __init__(self, what: str, failures: dict[str, Exception]):
        lines = [f"{what}: {len(failures)} robot(s) failed, the run must not start:"]
        lines += [f"  {name}: {err}" for name, err in failures.items()]
        super().__init__("\n".join(lines))
        self.failures = failures

    @property
    def fingerprint_mismatch(self) -> bool:
        return any(isinstance(e, FingerprintMismatch) for e in self.failures.values())


class LinkManager:
    def __init__(self, robots: Sequence[RobotLike], *, clock: Clock = time.monotonic,
                 settings: LinkSettings | None = None, on_state: Callable[[StateChange], None] | None = None,
                 fingerprint: int | None = None, opener=None):
        names = [r.name for r in robots]
        if len(set(names)) != len(names):
            raise ValueError(f"robot names must be unique, got {names}")
        self.robots = list(robots)
        self.clock = clock
        self.events: queue.SimpleQueue[StateChange] = queue.SimpleQueue()
        extra = {} if fingerprint is None else {"fingerprint": fingerprint}
        if opener is not None:  # (url, baud, timeout) -> port; default links.ports.open_port
            extra["opener"] = opener
        self.links = [RobotLink(r.port, r.name, clock=clock, events=self.events, on_state=on_state,
                                settings=settings or LinkSettings.for_robot(r.description),
                                robot_id=_robot_id(r), **extra, **_key_args(r))
                      for r in robots]
        _warn_test_keys(self.robots)
        self._threaded = False

    def __len__(self) -> int:
        return len(self.links)

    def __getitem__(self, name: str) -> RobotLink:
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(f"no robot named {name!r}; robots: {[l.name for l in self.links]}")

    # -------------------------------------------------------------- driving
    def poll(self) -> int:
        """Lockstep: read every link once, non-blocking."""
        frames = 0
        for link in self.links:
            frames += link.poll()
        return frames

    def _wait_all(self, done: Callable[[RobotLink], bool], timeout_s: float,
                  step: Callable[[], object] | None) -> None:
        deadline = self.clock() + timeout_s
        while True:
            if not self._threaded:
                self.poll()
            if all(done(l) for l in self.links) or self.clock() >= deadline:
                return
            if step is not None:
                step()
            else:
                time.sleep(0.001)  # real time: the reader threads (or the robots) move on

    def connect_all(self, step: Callable[[], object] | None = None, threaded: bool = False,
                    timeout_s: float | None = None) -> None:
        """Open and handshake every robot; raise FleetError listing each robot that failed."""
        self._threaded = threaded
        self._refuse_shared_ports()
        for link in self.links:
            if link.state != LinkState.FAILED:
                link.open(threaded=threaded)
        if timeout_s is None:
            timeout_s = max(l.settings.connect_budget_s for l in self.links)
        # A link that was ready and dropped again (a lossy radio) has connected: it
        # reconnects by itself, and the run loop stops its robot meanwhile.
        self._wait_all(lambda l: l.state == LinkState.FAILED or l.has_connected, timeout_s, step)
        failures = {}
        for link in self.links:
            if link.state == LinkState.FAILED or not link.has_connected:
                failures[link.name] = link.last_error or LinkError(
                    f"robot {link.name} at {link.url}: still {link.state} after {timeout_s:.1f} s")
        self._name_the_owners(failures)
        if failures:
            raise FleetError("connect", failures)

    def _refuse_shared_ports(self) -> None:
        """Two robots on one port would both talk to one robot: refuse them before opening."""
        by_port: dict[str, list[RobotLink]] = {}
        for link in self.links:
            by_port.setdefault(link.url, []).append(link)
        for url, links in by_port.items():
            if len(links) > 1:
                names = ", ".join(l.name for l in links)
                for link in links:
                    link.refuse(PortShared(f"robots {names} are given one port {url}: each robot "
                                           f"needs its own port; fix port = in the config"))

    def _name_the_owners(self, failures: dict[str, Exception]) -> None:
        """A robot answering with another robot's id: say whose it is, and when two robots
        took each other's ports, that they are swapped."""
        owner = {l.robot_id: l.name for l in self.links if l.robot_id is not None}
        for link in self.links:
            err = failures.get(link.name)
            if not isinstance(err, RobotIdMismatch) or err.robot_id not in owner:
                continue
            other = owner[err.robot_id]
            text = f"{err}; robot id {err.robot_id} is {other}'s"
            back = failures.get(other)
            if isinstance(back, RobotIdMismatch) and back.robot_id == link.robot_id:
                text += f": the ports of {link.name} and {other} are swapped"
            link.last_error = failures[link.name] = RobotIdMismatch(text, err.expected_id, err.robot_id)

    def configure_all(self, configs: Iterable | None = None, step: Callable[[], object] | None = None,
                      timeout_s: float | None = None) -> None:
        """Send each robot its config (default: from its description file) and check replies."""
        configs = list(configs) if configs is not None else [config_from_robot(r.description) for r in self.robots]
        if len(configs) != len(self.links):
            raise ValueError(f"{len(configs)} configs for {len(self.links)} robots")
        failures: dict[str, Exception] = {}
        for link, cfg in zip(self.links, configs):
            try:
                link.request_config(cfg)
            except LinkNotReady as exc:
                failures[link.name] = exc
        timeout_s = timeout_s if timeout_s is not None else max(l.settings.config_budget_s for l in self.links)
        self._wait_all(lambda l: l.name in failures or l.config_outcome is not None or l.config_given_up,
                       timeout_s, step)
        for link, cfg in zip(self.links, configs):
            outcome = link.config_outcome
            if link.name in failures:
                continue
            if outcome is None and link.config_given_up:
                failures[link.name] = link.last_error
            elif outcome is None:
                failures[link.name] = LinkError(f"no config_reply within {timeout_s:.1f} s")
            elif outcome.result == "bad_mac":   # the link's WrongKey: robot, id, key file
                failures[link.name] = link.last_error
            elif not outcome.accepted:
                failures[link.name] = LinkError(
                    f"rejected config field '{outcome.field}' = {getattr(cfg, outcome.field, '?')!r} ({outcome.result})")
        if failures:
            raise FleetError("configure", failures)

    def send_wheel_speeds(self, wheels: np.ndarray) -> np.ndarray:
        """Stream one (left, right) setpoint per robot from an (n, 2) array in rad/s.

        Returns the seq sent to each robot, -1 where its link was not ready (that robot's
        watchdog stops it; the others carry on).
        """
        w = np.asarray(wheels, dtype=float)
        if w.shape != (len(self.links), 2):
            raise ValueError(f"wheel speeds must have shape ({len(self.links)}, 2), got {w.shape}")
        rows = w.tolist()
        # One pass for the usual case (NaN fails every comparison), as floats: a handful of
        # numpy calls on a small array cost more; the reasons after.
        for left, right in rows:
            if not (_LEFT_LO <= left <= _LEFT_HI and _RIGHT_LO <= right <= _RIGHT_HI):
                self._refuse(w)
        seqs = [link.send_setpoint(left, right) for link, (left, right) in zip(self.links, rows)]
        return np.array([-1 if seq is None else seq for seq in seqs], dtype=int)

    def _refuse(self, w: np.ndarray) -> None:
        """Raise the error naming the robots whose setpoints cannot be sent."""
        if not np.isfinite(w).all():
            bad = [self.links[i].name for i in np.flatnonzero(~np.isfinite(w).all(axis=1))]
            raise ValueError(f"wheel speeds are not finite for robot(s) {bad}")
        outside = (w < _SETPOINT_LO) | (w > _SETPOINT_HI)
        if outside.any():
            i, j = np.argwhere(outside)[0]
            field = _WHEELS[j]
            raise ValueError(f"robot {self.links[i].name}: setpoint.{field.name} = {float(w[i, j])!r} {field.unit} "
                             f"outside [{field.min}, {field.max}]; saturate the wheel speeds first "
                             f"({int(outside.any(axis=1).sum())} robot(s) out of range, nothing was sent)")

    def stop_all(self) -> None:
        for link in self.links:
            link.stop()

    def close(self) -> None:
        """Stop and close every link; reader threads are joined in parallel, not one by one."""
        if self._threaded and len(self.links) > 1:
            with ThreadPoolExecutor(len(self.links)) as pool:
                list(pool.map(RobotLink.close, self.links))
        else:
            for link in self.links:
                link.close()

    def drain_events(self) -> list[StateChange]:
        out = []
        while not self.events.empty():   # the usual frame: nothing, and no exception raised
            try:
                out.append(self.events.get_nowait())
            except queue.Empty:
                break
        return out

    # -------------------------------------------------------------- reporting
    def ready_mask(self) -> np.ndarray:
        ready = LinkState.READY
        return np.array([l.state is ready for l in self.links], bool)

    def status(self) -> list[LinkStatus]:
        return [LinkStatus.of(l) for l in self.links]

    def stats_table(self) -> str:
        from mitotiani.links.table import format_status_table
        return format_status_table(self.status())
