"""The session of a simulated run: the simulator's world (plant, firmware backends, radio
links behind sim:// ports) and its camera, driven in lockstep by the frame source.

Each `read()` advances the world by one camera period, then returns either a rendered
frame (the host's real localizer finds the markers in it) or, in fast pose mode, the true
poses with Gaussian noise. Both show the world as it was `camera.latency_s` earlier and
carry that capture time, as a real camera's frame reaches the host after its exposure.
Faults of the config are applied here: an occluded marker is covered in the frame (or its
pose withheld), a link drop is an outage of that robot's radio. With `simulation.fleet =
"toleranced"` each robot is drawn as built (mitotiani_sim.fleet): its build drives the
world's plant, and the camera sees its marker where it was glued and at the height it sits
(rendered; fast mode moves the pose by the same perspective error).

The host reaches it through the simulator's entry point (`mitotiani_sim.plugin`), never by
importing it.
"""
from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from mitotiani.config.markers import config_placements
from mitotiani.links.fleet import LinkManager
from mitotiani.runner.config import ConfigError, ExperimentConfig
from mitotiani.runner.real import localizer_observer, make_localizer, projector
from mitotiani.runner.suite import Session
from mitotiani.vision import CameraPose, Frame, Intrinsics, PlaneMapping
from mitotiani.vision.marker_placement import axle_poses
from mitotiani_sim.camera import CameraModel, Occluder, Renderer, fast
from mitotiani_sim.fleet import (POSE_NOISE_STREAM, RobotStreams, draw_fleet, marker_heights,
                                 marker_offsets)
from mitotiani_sim.link import LinkConfig
from mitotiani_sim.contacts import Contacts
from mitotiani_sim.world import World

# After the last setpoint (Ctrl-C or the end), let the stops reach the robots.
SETTLE_S = 0.3
CONNECT_STEP_S = 0.01
# Heading noise in fast mode: position noise over the marker side (the heading comes from
# corners a marker side apart): 1 mm on an 80 mm marker gives 0.7 degrees.
_HEADING_NOISE_PER_M = 1.0


def _link_configs(run: ExperimentConfig) -> list[LinkConfig]:
    out = []
    for i, r in enumerate(run.robots):
        outages = tuple((f.t0, f.t1) for f in run.simulation.faults
                        if f.kind == "link_drop" and f.agent == i)
        out.append(LinkConfig(baud=r.description.link.baud, outages=outages,
                              **run.simulation.link))
    return out


class _SimSource:
    """Lockstep frame source: read() = advance the world one frame, then hand over the
    frame exposed one latency earlier. Fast mode returns (capture time, poses, delivery
    time); rendered mode a Frame with both times."""

    def __init__(self, run: ExperimentConfig, world: World, renderer: Renderer | None,
                 markers: np.ndarray | None = None, parallax=None):
        """markers: (n, 3) body-frame offset of each robot's marker (fleet.marker_offsets),
        None when every marker sits on its axle centre. parallax: where the host sees the
        marker centres xy (n, 2) of plates not at the height it assumes (fast mode; None:
        all at it)."""
        self.run, self.world, self.renderer = run, world, renderer
        self.markers, self.parallax = markers, parallax
        # The compiled camera's constants (camera/fast.py): no rows, nothing to apply.
        self._offsets = fast.NO_OFFSETS if markers is None else np.ascontiguousarray(markers, float)
        self._centre, self._factor = (fast.NO_CENTRE, fast.NO_FACTOR) if parallax is None else \
            (parallax.centre, parallax.factor)
        self.period = 1.0 / run.camera.fps
        # On the world's whole-µs clock, so that captures and deliveries never drift apart.
        self._period_us = int(round(self.period * 1e6))
        self._latency_us = int(round(run.camera.latency_s * 1e6))
        self._next_capture_us: int | None = None
        self._exposed: deque = deque()   # (capture time, true poses, hidden) not yet delivered
        # Each marker's detection noise is its own (adding a robot keeps the others').
        self.draws = RobotStreams(run.seed, POSE_NOISE_STREAM, run.n, 3)
        self.ids = np.array([r.marker_id for r in run.robots])
        self.occlusions = [f for f in run.simulation.faults if f.kind == "occlude"]
        sigma = run.simulation.pose_noise_m
        self.noise = np.array([sigma, sigma, sigma * _HEADING_NOISE_PER_M /
                               run.robots[0].description.geometry.marker_size_m])
        self.frames = 0
        self._none_hidden = np.zeros(run.n, bool)   # read only
        self._none_hidden.flags.writeable = False

    def hidden(self, t: float) -> np.ndarray:
        if not self.occlusions:
            return self._none_hidden
        mask = np.zeros(self.run.n, bool)
        for f in self.occlusions:
            if f.t0 <= t < f.t1:
                mask[f.agent] = True
        return mask

    def _advance_to(self, t_us: int) -> None:
        if t_us > self.world.t_us:
            self.world.advance((t_us - self.world.t_us) * 1e-6)

    def _expose_until(self, deliver_us: int) -> None:
        """Snapshot the world at every capture time up to the delivery; a capture before
        the first read (latency > the time since the start) is taken at the start."""
        if self._next_capture_us is None:
            self._next_capture_us = deliver_us - self._latency_us
        while self._next_capture_us <= deliver_us:
            self._advance_to(self._next_capture_us)
            t = self.world.now()
            self._exposed.append((t, self._seen_now(), self.hidden(t)))
            self._next_capture_us += self._period_us

    def _seen_now(self) -> np.ndarray:
        """_seen(world.poses()), in one compiled call."""
        plant = self.world.plant
        at = plant.substep_at(self.world.t_us)
        if at is None:
            return self._seen(plant.pose)
        seen = np.empty((self.run.n, 3))
        fast.seen_between(plant.path, at[0], at[1], self._offsets, self._centre, self._factor, seen)
        return seen

    def _seen(self, poses: np.ndarray) -> np.ndarray:
        """What the camera sees of the true poses: the markers, where they are glued."""
        seen = np.empty_like(poses)
        fast.seen(poses, self._offsets, self._centre, self._factor, seen)
        return seen

    def read(self):
        deliver_us = self.world.t_us + self._period_us
        self._expose_until(deliver_us)
        self._advance_to(deliver_us)
        self.frames += 1
        now = self.world.now()
        t, truth, hidden = self._exposed.popleft()
        if self.renderer is None:
            poses = np.empty_like(truth)
            fast.noisy(truth, self.draws.normal(), self.noise, hidden, poses)
            return t, poses, now
        covers = [self._cover(truth[i]) for i in np.flatnonzero(hidden)]
        return Frame(t, self.renderer.render(truth, self.ids, occluders=covers), delivered_s=now)

    def _cover(self, pose: np.ndarray):
        half = self.run.robots[0].description.geometry.body_radius_m * 1.5
        x, y = pose[:2]
        return Occluder.world_rect(x - half, y - half, x + half, y + half, z=0.5)


def _fast_observer(placements: np.ndarray | None):
    """Fast mode's observer: the noisy marker poses, turned into the axle centres' with
    the host's marker calibration (camera.markers) as the localizer does."""
    def observe(stamp, poses):
        if placements is not None:
            poses = axle_poses(poses, placements)
        return poses, np.isfinite(poses).all(axis=1)
    return observe


def _contacts(run: ExperimentConfig, robot) -> Contacts | None:
    """The contact model [simulation] asks for: robot bodies, walls, both or none."""
    sim = run.simulation
    if not (sim.contacts or sim.walls):
        return None
    return Contacts(robot.geometry.body_radius_m, run.workspace_m if sim.walls else None,
                    robots=sim.contacts)


def _named(world: World):
    """The world's contact events, the other robot by name (the host logs names)."""
    def drain() -> list[dict]:
        out = world.contacts.drain()
        for e in out:
            if "other" in e:
                e["other"] = world.names[e["other"]]
        return out
    return drain


@dataclass
class SimParts:
    """What the simulator builds for a run before any host code touches it: the world,
    the lockstep frame source, and the host's observer (and projector) of its frames."""

    world: World
    source: _SimSource
    observe: Callable
    project: Callable | None
    builds: list | None


def open_sim_parts(run: ExperimentConfig, starts: np.ndarray) -> SimParts:
    """The world and its camera for a run (open_sim_session adds the host's links);
    the world is closed again if the camera cannot be built."""
    descs = {r.description for r in run.robots}
    if len(descs) > 1:
        raise ConfigError("robots", "the simulator runs one robot description for all "
                          "robots; give every robot the same description", run.source)
    robot = run.robots[0].description
    try:
        links_cfg = _link_configs(run)
    except ValueError as exc:
        raise ConfigError("simulation.link", str(exc), run.source) from exc
    # The robots as built go to the world's plant and camera only: the host and the
    # firmware keep the description, as a lab knows its robots from their drawings.
    builds = draw_fleet(robot, run.n, run.seed) if run.simulation.fleet == "toleranced" else None
    try:
        world = World(starts, robot=robot, names=[r.name for r in run.robots],
                      backend=run.simulation.backend,
                      robot_ids=[r.marker_id % 256 for r in run.robots],
                      # each firmware gets its key as a flashed robot has it in its EEPROM
                      robot_keys=[None if r.key is None else r.key.load() for r in run.robots],
                      link=links_cfg, seed=run.seed, builds=builds,
                      contacts=_contacts(run, robot))
    except ValueError as exc:
        raise ConfigError("simulation.backend", str(exc), run.source) from exc
    try:
        renderer = project = parallax = None
        camera = CameraModel.from_config({"width": run.camera.width, "height": run.camera.height})
        heights = None if builds is None else marker_heights(robot, builds)
        if run.simulation.pose_mode == "rendered":
            renderer = Renderer(camera, [r.marker_id for r in run.robots], robot=robot,
                                dictionary=getattr(cv2.aruco, run.camera.dictionary),
                                seed=run.seed, plate_heights_m=heights)
            # The host is calibrated exactly: the simulated camera is its ground truth.
            mapping = PlaneMapping(Intrinsics(camera.K, camera.dist, camera.width, camera.height),
                                   CameraPose(camera.rvec, camera.t))
            observe = localizer_observer(make_localizer(run, mapping))
            project = projector(mapping)
        else:
            observe = _fast_observer(config_placements(run))
            if heights is not None:     # the perspective error the rendered camera shows
                parallax = camera.plane_projector(heights, robot.geometry.height_m)
        source = _SimSource(run, world, renderer, parallax=parallax,
                            markers=None if builds is None else marker_offsets(builds))
    except Exception:
        world.close()
        raise
    return SimParts(world, source, observe, project, builds)


def open_sim_session(run: ExperimentConfig, starts: np.ndarray) -> Session:
    parts = open_sim_parts(run, starts)
    world, source, observe, project, builds = \
        parts.world, parts.source, parts.observe, parts.project, parts.builds
    links = None
    try:
        step = lambda: world.advance(CONNECT_STEP_S)  # noqa: E731
        links = LinkManager(run.robots, clock=world.now)
        links.connect_all(step=step)
        links.configure_all(step=step)
    except Exception:
        if links is not None:
            links.close()
        world.close()
        raise

    def after_stop() -> None:
        world.advance(SETTLE_S)
        links.poll()

    def close() -> None:
        links.close()
        world.close()

    # Run time is world time: the handshake takes the first tenths of a second of the
    # convergence stage, and fault times in the config are exact on the world's clock.
    return Session(source=source, observe=observe, links=links, lockstep=True, time_origin=0.0,
                   project=project, after_stop=after_stop, close=close,
                   sim=world, events=None if world.contacts is None else _named(world),
                   mode={"mode": "simulation", "backend": run.simulation.backend,
                         "pose_mode": run.simulation.pose_mode,
                         "connect_time_s": world.now(), "fleet": run.simulation.fleet,
                         **({} if builds is None else {"builds": [b.to_dict() for b in builds]})})
