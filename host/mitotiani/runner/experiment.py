"""The run loop, the same for real robots and for the simulator.

Per camera frame: observe (localize every robot) → control (reference with perturbations,
consensus, DDR mapping with saturation) → wheel setpoints through the links → log. In
lockstep simulation the frame source advances the world by one frame per `read()`; with
real robots `read()` waits for the camera. The loop never learns which one it drives.

Faults: a robot whose marker is not seen, or whose link is lost, gets zero wheel speeds and
shows its neighbours no error in the consensus term (so they do not chase a robot that
cannot follow); back, it is let in again gradually (control/membership.py). A link that
drops is reported, its robot stops on its own watchdog and the link reconnects by itself;
Ctrl-C (KeyboardInterrupt) stops every robot, closes the log and is re-raised.

Live page (mitotiani.live): an optional observer is given every frame's log table and every
event, and hands back the operator's stop/resume requests once per frame; a robot it holds
gets a stop frame at once and zero setpoints until it is resumed.
"""
from __future__ import annotations

import operator
from dataclasses import dataclass, field
from typing import Any, Protocol
from collections.abc import Callable

import numpy as np

from mitotiani import protocol
from mitotiani.control.membership import Membership
from mitotiani.control.ddr import DdrGeometry, unicycle_from_wheel_rows
from mitotiani.control.step import ControlStep
from mitotiani.links.fleet import LinkManager
from mitotiani.links.state import LinkState
from mitotiani.runner.build import build_controller, build_stages
from mitotiani.runner.config import ExperimentConfig
from mitotiani.runner import frame_kernel, signals
from mitotiani.runner.latency import ForwardPredictor
from mitotiani.runner.log import COLUMNS, STAGE_CONVERGE, STAGE_TRACK, RunLog


class FrameSource(Protocol):
    # A vision Frame, (capture time, observation) or (capture time, observation, delivery
    # time); without a delivery time the frame counts as delivered when captured.
    def read(self) -> Any | None: ...


# observe(capture time, observation) -> (poses (n, 3) of the axle centres at capture,
# seen (n,) bool); the loop predicts them to the control time (runner/latency.py).
Observer = Callable[[float, Any], tuple[np.ndarray, np.ndarray]]
# on_frame(t, observation, desired (n, 2), measured (n, 2)): e.g. the video recorder
FrameHook = Callable[[float, Any, np.ndarray, np.ndarray], None]


class LiveHook(Protocol):
    """What the loop asks of a live page's observer (mitotiani.live.LiveObserver)."""
    held: np.ndarray                               # (n,) bool: robots held at zero

    def begin(self, cfg: ExperimentConfig) -> None: ...
    def changes(self) -> list: ...                 # HoldChange: stop/resume since last frame
    def frame(self, t: float, table: np.ndarray, links: LinkManager) -> None: ...
    def event(self, record: dict) -> None: ...
    def end(self, frames: int, t_end: float, interrupted: bool) -> None: ...


@dataclass
class RunResult:
    name: str
    frames: int = 0
    t_end: float = 0.0
    interrupted: bool = False
    lost_events: int = 0
    link_events: int = 0
    events: list[dict] = field(default_factory=list)


class _Wheels:
    """Wheel speeds → (v, ω) per robot (robots may have different descriptions), for the
    predictor; the other way is the control step's (control/step.py)."""

    def __init__(self, geoms: list[DdrGeometry]):
        self.radius = [float(g.wheel_radius_m) for g in geoms]
        self.base = [float(g.wheel_base_m) for g in geoms]

    def unicycle(self, wheels: np.ndarray) -> tuple[list, list]:
        """(v, ω) of (n, 2) wheel speeds, as floats (numpy's own bits)."""
        return unicycle_from_wheel_rows(wheels.tolist(), self.radius, self.base)


_LINK_COLUMNS = ("link_ok", "speed_l", "speed_r", "status", "ack_seq", "rtt_ms",
                 "setpoints_sent", "telemetry_rx", "rx_rejected", "drops", "reconnects")
_NO_TELEMETRY = (float("nan"),) * 4
# Log columns by position: the link block is one slice of the frame's table.
_C = {name: i for i, name in enumerate(COLUMNS)}
_LINKS0 = _C[_LINK_COLUMNS[0]]
assert COLUMNS[_LINKS0:_LINKS0 + len(_LINK_COLUMNS)] == _LINK_COLUMNS
# The compiled fill (runner/frame_kernel.py) writes the columns before them by position.
assert COLUMNS[:len(frame_kernel.COLUMNS)] == frame_kernel.COLUMNS
assert COLUMNS[len(frame_kernel.COLUMNS)] == _LINK_COLUMNS[0]
_fill_row = frame_kernel.fill


class _Command:
    """One frame's command and what it was computed from, handed from step to step."""

    __slots__ = ("t", "pose", "seen", "all_seen", "xi", "xi_d", "xi_d_dot", "u", "wheels",
                 "stopped", "meas")

    def __init__(self, t, pose, seen, all_seen, xi, xi_d, xi_d_dot, u, wheels, stopped):
        self.t, self.pose, self.seen, self.all_seen = t, pose, seen, all_seen
        self.xi, self.xi_d, self.xi_d_dot, self.u = xi, xi_d, xi_d_dot, u
        self.wheels, self.stopped = wheels, stopped   # (n, 2) rad/s as sent; (n,) bool
        self.meas = xi                 # the measured point as logged: NaN where not seen


# speed_left, speed_right, status, last_setpoint_seq of a telemetry message in one C call
_TELEMETRY_COLUMNS = operator.itemgetter(*(protocol.Telemetry._fields.index(f) for f in (
    "speed_left", "speed_right", "status", "last_setpoint_seq")))


def _link_table(links: LinkManager) -> list[tuple]:
    """The link columns of the log, n rows of len(_LINK_COLUMNS)."""
    rows = []
    ready, nan = LinkState.READY, float("nan")
    for link in links.links:
        tm, c, echo = link.telemetry, link.counters, link.rtt.echo
        rows.append((
            link.state is ready,
            *(_TELEMETRY_COLUMNS(tm) if tm else _NO_TELEMETRY),
            echo[-1] * 1000.0 if echo else nan,
            c.setpoints_sent, c.telemetry_received, sum(c.rejected.values()), c.drops,
            c.reconnects))
    return rows


def unpack_frame(item: Any) -> tuple[float, Any, float]:
    """(capture time, observation, delivery time) of what a frame source returned."""
    if hasattr(item, "timestamp_s"):
        delivered = getattr(item, "delivered_s", None)
        return item.timestamp_s, item, item.timestamp_s if delivered is None else delivered
    if len(item) == 3:
        return item
    stamp, observation = item
    return stamp, observation, stamp


class Experiment:
    """One run: `run()` loops until the duration is reached, the source ends or Ctrl-C."""

    def __init__(self, cfg: ExperimentConfig, source: FrameSource, observe: Observer,
                 links: LinkManager, log: RunLog, *, on_frame: FrameHook | None = None,
                 on_event: Callable[[dict], None] | None = None,
                 progress: Callable[[float], None] | None = None,
                 after_stop: Callable[[], None] | None = None, lockstep: bool = True,
                 time_origin: float | None = None, live: LiveHook | None = None,
                 world_events: Callable[[], list[dict]] | None = None):
        self.cfg = cfg
        self.source = source
        self.observe = observe
        self.links = links
        self.log = log
        self.on_frame = on_frame
        self.on_event = on_event          # e.g. tell the operator at once
        self.progress = progress
        self.after_stop = after_stop      # e.g. let the simulated world deliver the stop
        self.lockstep = lockstep          # poll the links each frame (no reader threads)
        self.time_origin = time_origin    # source time of t = 0; None: the first frame
        self.world_events = world_events  # a simulated world's events (contacts), source time
        self._t_start = time_origin
        self.live = live                  # the operator's page: sees every frame, may hold robots
        self.controller = build_controller(cfg)
        self.stages = build_stages(cfg, self.controller)
        geoms = [DdrGeometry.from_robot(r.description) for r in cfg.robots]
        self.mapper = _Wheels(geoms)
        self.step = ControlStep(self.controller, geoms)   # compiled loops (control/step_kernel.py)
        self.names = [r.name for r in cfg.robots]
        self.predict = ForwardPredictor(cfg.n, cfg.camera.predict)
        self.membership = Membership(cfg.n)
        self._row = np.empty((cfg.n, len(COLUMNS)))   # the frame's log table
        self._links_view = self._row[:, _LINKS0:_LINKS0 + len(_LINK_COLUMNS)]
        self.safety = None
        if cfg.safety.enabled:          # imported only then: a run without it needs no QP solver
            from mitotiani.control.safety import SafetyFilter
            self.safety = SafetyFilter.from_config(cfg)

    def run(self) -> RunResult:
        cfg, n = self.cfg, self.cfg.n
        result = RunResult(self.cfg.name)
        seen_before = np.ones(n, bool)
        t, t_start = 0.0, self.time_origin
        self._t_start = t_start
        period = 1.0 / cfg.camera.fps
        if self.live is not None:
            self.live.begin(cfg)
        try:
            with signals.deferred():      # a SIGTERM waits for the next frame
                while True:
                    signals.raise_pending()
                    item = self.source.read()
                    if item is None:
                        self._event(result, t, "source_ended")
                        break
                    stamp, observation, now = unpack_frame(item)
                    # Run time is control time: when the frame reached the host.
                    t_start = now if t_start is None else t_start
                    self._t_start = t_start
                    t = float(now - t_start)
                    if t > cfg.duration_s + 0.5 * period:
                        break
                    self._step(t, stamp, now, observation, seen_before, result)
                    result.frames += 1
                    result.t_end = t
                    if self.progress:
                        self.progress(t)
        except KeyboardInterrupt as exc:     # Ctrl-C, or runner.signals.Stopped (SIGTERM...)
            result.interrupted = True
            self._event(result, t, "interrupted",
                        detail=f"{str(exc) or 'Ctrl-C'}: stopping every robot")
            raise
        finally:
            self.links.stop_all()
            if self.after_stop is not None:
                self.after_stop()
            for change in self.links.drain_events():
                self._link_event(result, t, change)
            self._event(result, t, "end", frames=result.frames,
                        interrupted=result.interrupted)
            if self.live is not None:
                self.live.end(result.frames, result.t_end, result.interrupted)
        return result

    def _step(self, t: float, stamp: float, now: float, observation: Any,
              seen_before: np.ndarray, result: RunResult) -> None:
        """One camera frame, in the order the module docstring gives."""
        pose, seen = self._observe(stamp, observation, now)
        self._news(t, seen, seen_before, result)
        cmd = self._control(t, pose, seen, result)
        self._send(now, cmd)
        row = self._record(t, cmd)
        if self.on_frame is not None:
            self.on_frame(t, observation, cmd.xi_d, cmd.meas)
        if self.live is not None:     # its own copy: the table is written over next frame
            self.live.frame(t, row.copy(), self.links)

    def _observe(self, stamp: float, observation: Any, now: float) -> tuple[np.ndarray, np.ndarray]:
        """Poses (n, 3) predicted to the control time, and which robots were seen."""
        pose, seen = self.observe(stamp, observation)
        pose = np.asarray(pose, float)
        seen = np.asarray(seen, bool) & np.isfinite(pose).all(axis=1)
        return self.predict(stamp, pose, seen, now), seen

    def _news(self, t: float, seen: np.ndarray, seen_before: np.ndarray,
              result: RunResult) -> None:
        """What happened since the last frame: link changes, the world's events (contacts),
        markers lost or found."""
        if self.lockstep:
            self.links.poll()
        for change in self.links.drain_events():
            self._link_event(result, t, change)
        if self.world_events is not None:
            for e in self.world_events():
                self._event(result, float(e.pop("t") - self._t_start), e.pop("kind"),
                            **{"robot": self.names[e.pop("robot")], **e})
        changed = seen != seen_before
        if changed.any():
            for i in np.flatnonzero(changed):
                kind = "marker_found" if seen[i] else "marker_lost"
                result.lost_events += kind == "marker_lost"
                self._event(result, t, kind, robot=self.names[i],
                            detail="resuming" if seen[i] else "commanded to stop")
            seen_before[:] = seen

    def _control(self, t: float, pose: np.ndarray, seen: np.ndarray,
                 result: RunResult) -> _Command:
        """Reference, consensus (with membership), safety filter and saturated wheels."""
        xi_d, xi_d_dot, alpha = self.stages.at(t)      # the stage's reference and gain
        # Robots in the loop: seen, and their link ready (a lost link is a lost robot).
        active = seen & self.links.ready_mask()
        all_seen = bool(seen.all())
        stopped = ~active                      # out of the loop, or held by the operator
        if self.live is not None:              # before the filter: held robots are obstacles
            stopped = stopped | self._operator(t, result)
        if self.safety is None and active.all() and self.membership.all_in:
            # The usual frame: nothing acts between the parts, so one compiled call.
            xi, u, wheels, _ = self.step.run(pose, xi_d, xi_d_dot, alpha)
        else:
            xi, u, wheels = self._control_parts(t, pose, seen, all_seen, active, stopped,
                                                xi_d, xi_d_dot, alpha, result)
        if stopped.any():
            wheels[stopped] = 0.0
        return _Command(t, pose, seen, all_seen, xi, xi_d, xi_d_dot, u, wheels, stopped)

    def _control_parts(self, t: float, pose: np.ndarray, seen: np.ndarray, all_seen: bool,
                       active: np.ndarray, stopped: np.ndarray, xi_d: np.ndarray,
                       xi_d_dot: np.ndarray, alpha: float,
                       result: RunResult) -> tuple[np.ndarray, ...]:
        """(ξ, u, wheels) by the step's parts, with the membership weights and the safety
        filter acting between them; unseen robots have e = 0 and get wheels for θ = 0."""
        step = self.step
        safe_pose = pose if all_seen else np.where(seen[:, None], pose, 0.0)
        xi, heading = step.point(safe_pose)
        if not all_seen:
            xi = np.where(seen[:, None], xi, xi_d)
        shown = None
        if not (active.all() and self.membership.all_in):
            err_now = xi - xi_d
            shown = self.membership.shown(t, active, np.hypot(err_now[:, 0], err_now[:, 1]))
        u = step.command(xi, xi_d, xi_d_dot, alpha, shown)
        if self.safety is not None:     # [safety]: barrier certificates on u (control/safety.py)
            # Seen robots that will stand still (link lost, held): avoided, not steered.
            filtered = self.safety(safe_pose, xi, u, seen, fixed=seen & stopped)
            if filtered.changed.any() or not filtered.solved:
                self._event(result, t, "safety_filter", **filtered.detail(u, self.names))
            u = filtered.u
        cmd = step.wheels(heading, u)
        return xi, u, np.column_stack([cmd.left, cmd.right])

    def _send(self, now: float, cmd: _Command) -> None:
        """The wheel setpoints to the robots; the predictor learns what was commanded."""
        self.predict.commanded(now, *self.mapper.unicycle(cmd.wheels))
        self.links.send_wheel_speeds(cmd.wheels)

    def _record(self, t: float, cmd: _Command) -> np.ndarray:
        """The frame's log table (robot by index, NaN where not measured), written."""
        if not cmd.all_seen:             # what on_frame is shown: NaN where not measured
            cmd.meas = np.where(cmd.seen[:, None], cmd.xi, np.nan)
        row = self._row                  # written over every frame: the log copies it
        _fill_row(row, t, STAGE_TRACK if t >= self.cfg.converge_s else STAGE_CONVERGE,
                  cmd.xi_d, cmd.xi_d_dot, cmd.xi, cmd.pose, cmd.seen, cmd.u, cmd.wheels,
                  cmd.stopped)
        self._links_view[...] = _link_table(self.links)   # converted as they are copied
        self.log.frame_table(row)
        return row

    def _operator(self, t: float, result: RunResult) -> np.ndarray:
        """Apply the page's stop/resume requests: a stop frame now, then zero setpoints."""
        for change in self.live.changes():
            if change.stop:
                for i in change.robots:
                    self.links.links[i].stop()
            self._event(result, t, change.kind, robot=change.robot, detail=change.reason,
                        requested_t=change.requested_t,
                        robots=[self.names[i] for i in change.robots])
        return self.live.held

    def _event(self, result: RunResult, t: float, kind: str, robot: str | None = None,
               **detail: Any) -> None:
        record = {"t": t, "kind": kind, "robot": robot, **detail}
        result.events.append(record)
        if self.on_event is not None:
            self.on_event(record)
        if self.live is not None:
            self.live.event(record)
        self.log.event(t, kind, robot, **detail)

    def _link_event(self, result: RunResult, t: float, change) -> None:
        # The link's clock is the frame source's (world time, or monotonic with a camera):
        # log the change when it happened, not when the loop noticed it.
        if self._t_start is not None and np.isfinite(change.time_s):
            t = float(change.time_s - self._t_start)
        result.link_events += 1
        self._event(result, t, f"link_{change.new}", robot=change.link,
                    detail=change.reason, previous=str(change.old),
                    error=None if change.error is None else str(change.error))
