"""The drive of `mitotiani calibrate markers`: each robot in turn spins in place, stops,
drives a short straight line forwards and stops, while the others stand still; the
camera's marker poses of both moves go to the placement estimator
(mitotiani.vision.marker_placement).

It runs on any `runner.suite.Session`, real or simulated, frame by frame like the run
loop: setpoints are streamed every frame (the firmware's watchdog stops a robot that gets
none), every robot is stopped at the end, on any error and on Ctrl-C. The wheels turn at
equal and opposite, then equal, speeds (what the estimator's model assumes), within a
share of the robot's top wheel speed; the line is driven only in a direction where it
stays inside the workspace and clear of the other robots, and the drive stops if the
robot leaves that room anyway.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Callable

import numpy as np

from mitotiani.runner import signals
from mitotiani.runner.config import ExperimentConfig
from mitotiani.runner.experiment import unpack_frame
from mitotiani.vision import VisionError
from mitotiani.vision.marker_placement import PlacementEstimate, estimate_placement


class MarkerDriveError(RuntimeError):
    """The drive could not be done (a marker or a link lost, no room, a robot that does
    not move); every robot has been stopped. The message names the robot and what to do."""


@dataclass(frozen=True)
class DriveSettings:
    spin_rad_s: float = 3.0         # body turn rate of the spin (the wheels' speed follows)
    turns: float = 1.5              # the spin sweeps at least this many turns (measured)
    line_m: float = 0.2             # length of the straight line
    line_m_s: float = 0.1           # its speed
    settle_s: float = 0.4           # frames after each new command are left out: the wheels'
                                    # ramp, the PID and the camera's latency
    pause_s: float = 0.5            # standing still between moves
    speed_share: float = 0.5        # at most this share of the robot's top wheel speed
    margin_m: float = 0.05          # room kept beyond the line and the body radius
    lost_s: float = 1.0             # a robot unseen (or its link down) this long stops the drive
    cone_rad: float = math.radians(20)   # the line needs room this far either side
    aim_share: float = 0.2          # turning towards the free space: this share of the spin
    aim_rad: float = math.radians(3)     # close enough to the heading aimed at


@dataclass
class RobotDrive:
    name: str
    spin: list = field(default_factory=list)    # (capture time, x, y, theta) marker poses
    line: list = field(default_factory=list)
    estimate: PlacementEstimate | None = None
    error: str | None = None                    # why it could not be estimated


def _poses(rows: list) -> np.ndarray:
    """(frames, 3) marker poses of recorded (time, x, y, theta) rows."""
    return np.array(rows, float).reshape(-1, 4)[:, 1:]


def free_run(pos: np.ndarray, angles: np.ndarray, half: tuple[float, float], radius: float,
             others: np.ndarray) -> np.ndarray:
    """How far (m) a disc of `radius` at `pos` can travel along each direction in `angles`
    before it leaves the workspace box (half-extents `half`) or touches a disc of the same
    radius at one of `others` (k, 2)."""
    u = np.column_stack([np.cos(angles), np.sin(angles)])
    room = np.asarray(half, float) - radius
    with np.errstate(divide="ignore", invalid="ignore"):
        to_wall = np.where(u > 0, (room - pos) / u, np.where(u < 0, (-room - pos) / u, np.inf))
    run = np.maximum(to_wall.min(axis=1), 0.0)
    for o in np.asarray(others, float).reshape(-1, 2):
        d = o - pos
        along = u @ d
        gap2 = (2 * radius) ** 2 - (d @ d - along ** 2)
        inside = d @ d < (2 * radius) ** 2
        hit = np.where(gap2 >= 0, along - np.sqrt(np.maximum(gap2, 0.0)), np.inf)
        hit = np.where(inside, np.where(along > 0, 0.0, np.inf), np.where(hit >= 0, hit, np.inf))
        run = np.minimum(run, hit)
    return run


class MarkerDrive:
    """Drives one session's robots in turn; `run()` returns one RobotDrive each."""

    def __init__(self, cfg: ExperimentConfig, session, settings: DriveSettings = DriveSettings(),
                 on_robot: Callable[[RobotDrive], None] | None = None):
        self.cfg, self.session, self.s = cfg, session, settings
        self.on_robot = on_robot
        self.half = (cfg.workspace_m[0] / 2, cfg.workspace_m[1] / 2)
        self.last = np.full((cfg.n, 3), np.nan)   # last seen marker poses
        self.now = 0.0

    # ------------------------------------------------------------------ frames
    def _frame(self, wheels: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Read a frame, observe, send `wheels` (n, 2); (capture time, poses, seen)."""
        signals.raise_pending()
        item = self.session.source.read()
        if item is None:
            raise MarkerDriveError("the camera gave no more frames")
        stamp, observation, self.now = unpack_frame(item)
        poses, seen = self.session.observe(stamp, observation)
        poses = np.asarray(poses, float)
        seen = np.asarray(seen, bool) & np.isfinite(poses).all(axis=1)
        self.last[seen] = poses[seen]
        if self.session.lockstep:
            self.session.links.poll()
        self.session.links.drain_events()
        self.session.links.send_wheel_speeds(wheels)
        return stamp, poses, seen

    def _wheel_speeds(self, i: int) -> tuple[float, float]:
        d = self.cfg.robots[i].description
        g, top = d.geometry, d.limits.max_wheel_speed_rad_s * self.s.speed_share
        spin = min(self.s.spin_rad_s * g.wheel_base_m / (2 * g.wheel_radius_m), top)
        line = min(self.s.line_m_s / g.wheel_radius_m, top)
        return spin, line

    # ------------------------------------------------------------------ moves
    def _move(self, i: int, left: float, right: float, record: list | None,
              done: Callable[[np.ndarray, float], bool], timeout_s: float, what: str) -> None:
        """Drive robot i at (left, right) until done(pose, elapsed) on a frame where it was
        seen; frames captured settle_s after the start are recorded."""
        wheels = np.zeros((self.cfg.n, 2))
        wheels[i] = left, right
        name = self.cfg.robots[i].name
        start = self.now
        unseen_since = None
        while True:
            stamp, poses, seen = self._frame(wheels)
            elapsed = self.now - start
            ready = bool(self.session.links.ready_mask()[i])
            if seen[i] and ready:
                unseen_since = None
                if record is not None and stamp >= start + self.s.settle_s:
                    record.append((stamp, *poses[i]))
                self._check_room(i, poses[i])
                if done(poses[i], elapsed):
                    return
            elif unseen_since is None:
                unseen_since = self.now
            elif self.now - unseen_since > self.s.lost_s:
                why = "its link is down" if not ready else "the camera lost its marker"
                raise MarkerDriveError(f"{name}: {why} for {self.s.lost_s:g} s while it was to "
                                       f"{what}; check it and calibrate again")
            if elapsed > timeout_s:
                raise MarkerDriveError(f"{name} did not {what} within {timeout_s:.0f} s: are its "
                                       "wheels free and its battery charged?")

    def _check_room(self, i: int, pose: np.ndarray) -> None:
        """Stop the drive if robot i comes near the workspace edge or another robot."""
        radius = self.cfg.robots[i].description.geometry.body_radius_m
        others = np.delete(self.last[:, :2], i, axis=0)
        others = others[np.isfinite(others).all(axis=1)]
        outside = np.any(np.abs(pose[:2]) > np.asarray(self.half) - radius + 1e-9)
        close = len(others) and np.min(np.hypot(*(others - pose[:2]).T)) < 2 * radius
        if outside or close:
            where = "the workspace edge" if outside else "another robot"
            raise MarkerDriveError(f"{self.cfg.robots[i].name} came within its body radius of {where} "
                                   f"at ({pose[0]:.2f}, {pose[1]:.2f}) m: give it room and calibrate again")

    def _room(self, i: int, pose: np.ndarray, angles: np.ndarray) -> np.ndarray:
        radius = self.cfg.robots[i].description.geometry.body_radius_m
        others = np.delete(self.last[:, :2], i, axis=0)
        others = others[np.isfinite(others).all(axis=1)]
        return free_run(pose[:2], angles, self.half, radius, others)

    def _aim(self, i: int, w_spin: float) -> None:
        """Turn robot i slowly (little overshoot) to the heading with the most room for the
        line, a cone of cone_rad either side included; refuse when none has enough."""
        s, pose = self.s, self.last[i]
        angles = np.radians(np.arange(0.0, 360.0, 5.0))
        cone = self._room(i, pose, (angles[:, None] + np.array([-s.cone_rad, 0.0, s.cone_rad])).ravel())
        room = cone.reshape(len(angles), 3).min(axis=1)
        best = int(np.argmax(room))
        if room[best] < s.line_m + s.margin_m:
            name = self.cfg.robots[i].name
            raise MarkerDriveError(f"{name} has no room for a {s.line_m:g} m line from "
                                   f"({pose[0]:.2f}, {pose[1]:.2f}) m in any direction: move it "
                                   "towards the middle of the workspace, away from the others")
        target = angles[best]
        turn = math.remainder(target - pose[2], 2 * math.pi)
        if abs(turn) <= s.aim_rad:
            return
        w = math.copysign(w_spin * s.aim_share, turn)

        def aimed(p: np.ndarray, elapsed: float) -> bool:
            return math.remainder(target - p[2], 2 * math.pi) * math.copysign(1.0, turn) <= s.aim_rad

        self._move(i, -w, w, None, aimed, abs(turn) / (s.spin_rad_s * s.aim_share) * 3 + 2,
                   "turn towards the free space")
        self._pause()

    def _pause(self) -> None:
        """Every robot still for pause_s (from the first frame in it)."""
        self._frame(np.zeros((self.cfg.n, 2)))
        start = self.now
        while self.now - start < self.s.pause_s:
            self._frame(np.zeros((self.cfg.n, 2)))

    def _look(self) -> None:
        """Still, until every robot has been seen (the room checks need them all)."""
        self._pause()
        start = self.now
        while not np.isfinite(self.last).all():
            if self.now - start > self.s.lost_s:
                names = [r.name for r, p in zip(self.cfg.robots, self.last) if not np.isfinite(p).all()]
                raise MarkerDriveError(f"the camera does not see the marker of {', '.join(names)}: "
                                       "put every robot of the config in view, marker up")
            self._frame(np.zeros((self.cfg.n, 2)))

    def _drive_one(self, i: int) -> RobotDrive:
        s, name = self.s, self.cfg.robots[i].name
        out = RobotDrive(name)
        w_spin, w_line = self._wheel_speeds(i)
        g = self.cfg.robots[i].description.geometry
        omega = 2 * w_spin * g.wheel_radius_m / g.wheel_base_m
        swept = [0.0, None]                     # heading swept, last heading

        def spun(pose: np.ndarray, elapsed: float) -> bool:
            if swept[1] is not None:
                swept[0] += abs(math.remainder(pose[2] - swept[1], 2 * math.pi))
            swept[1] = pose[2]
            return swept[0] >= s.turns * 2 * math.pi

        turn_s = 2 * math.pi / omega
        self._move(i, -w_spin, w_spin, out.spin, spun, (s.turns + 1) * turn_s + 2 * s.settle_s + 2,
                   "spin in place")
        self._pause()
        self._aim(i, w_spin)
        pose = self.last[i]
        if self._room(i, pose, np.array([pose[2]]))[0] < s.line_m + s.margin_m / 2:
            raise MarkerDriveError(f"{name} has no room for a {s.line_m:g} m line from "
                                   f"({pose[0]:.2f}, {pose[1]:.2f}) m heading "
                                   f"{math.degrees(pose[2]):.0f} deg: move it towards the middle "
                                   "of the workspace, away from the others")
        start_xy = pose[:2].copy()

        def far(pose: np.ndarray, elapsed: float) -> bool:
            return bool(np.hypot(*(pose[:2] - start_xy)) >= s.line_m)

        v = w_line * g.wheel_radius_m
        self._move(i, w_line, w_line, out.line, far, 3 * s.line_m / v + 2 * s.settle_s + 2,
                   "drive straight")
        self._pause()
        try:
            out.estimate = estimate_placement(_poses(out.spin), _poses(out.line),
                                              wheel_base_m=g.wheel_base_m)
        except VisionError as exc:
            out.error = str(exc)
        return out

    def run(self) -> list[RobotDrive]:
        out = []
        links = self.session.links
        try:
            with signals.deferred():
                self._look()                    # where every robot stands, before any moves
                for i in range(self.cfg.n):
                    out.append(self._drive_one(i))
                    if self.on_robot is not None:
                        self.on_robot(out[-1])
        finally:
            links.stop_all()
            if self.session.after_stop is not None:
                self.session.after_stop()
        return out
