"""Checks of a parsed config that need the rest of the system: the controller's stability
(continuous and as sampled by the camera), the formation's geometry and speed against the
robots and the workspace, the perturbations' points, the camera's dictionary and
calibration, and the ports. All run before anything moves; each error names the config key
at fault."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import cv2
import numpy as np

from mitotiani.config import ConfigError, ExperimentConfig
from mitotiani.config.markers import config_placements
from mitotiani.control.formation import check_spacing, sample_times
from mitotiani.control.sampled import check_sampled
from mitotiani.runner.build import build_controller, build_formation, build_topology

# Random starts are drawn with rejection sampling; beyond this share of the free area
# covered by robot footprints (squares of side 2 r) sampling stalls, so refuse earlier.
MAX_START_COVERAGE = 0.35
SAMPLE_DT_S = 0.05
_WORKSPACE_CHUNK = 20_000     # sample times per chunk of the workspace check
# The reference may ask at most this share of a robot's top speed (max wheel speed x wheel
# radius): the rest is headroom for the tracking and consensus terms to close errors and
# for the turns a DDR makes to follow its control point (docs/experiments.md).
SPEED_MARGIN = 0.8


def body_radius(cfg: ExperimentConfig) -> float:
    return max(r.description.geometry.body_radius_m for r in cfg.robots)


def start_area(cfg: ExperimentConfig) -> tuple[float, float]:
    """Half-extents of the box where random starts are drawn."""
    w, h = cfg.workspace_m
    m = cfg.start_margin_m + body_radius(cfg)
    return w / 2 - m, h / 2 - m


def check_workspace_fits(cfg: ExperimentConfig) -> None:
    hx, hy = start_area(cfg)
    if hx <= 0 or hy <= 0:
        raise ConfigError("workspace", f"{cfg.workspace_m[0]:g} x {cfg.workspace_m[1]:g} m leaves "
                          "no room for random starts after workspace.start_margin_m and the "
                          "robot body radius", cfg.source)
    side = 2 * body_radius(cfg)
    capacity = int(MAX_START_COVERAGE * (2 * hx) * (2 * hy) / side ** 2)
    if cfg.n > capacity:
        raise ConfigError("robots", f"{cfg.n} robots of body radius {side / 2:g} m do not fit "
                          f"in the {cfg.workspace_m[0]:g} x {cfg.workspace_m[1]:g} m workspace "
                          f"(at most {capacity} random starts); use fewer robots or a larger "
                          "[workspace]", cfg.source)


def top_speed(robot) -> float:
    """The robot's top straight-line speed [m/s]."""
    d = robot.description
    return d.limits.max_wheel_speed_rad_s * d.geometry.wheel_radius_m


def floor_limit(cfg: ExperimentConfig) -> np.ndarray:
    """Half-extents of the floor a robot's control point may be sent to."""
    w, h = cfg.workspace_m
    return np.array([w / 2, h / 2]) - body_radius(cfg)


def check_formation(cfg: ExperimentConfig) -> None:
    """Robots never on (or too near) the same point, never outside the workspace and never
    asked to move faster than they can."""
    formation = build_formation(cfg)
    side = 2 * body_radius(cfg)
    try:
        check_spacing(formation, side, horizon_s=cfg.duration_s, dt_s=SAMPLE_DT_S)
    except ConfigError as exc:
        raise ConfigError("formation", f"{exc.reason} (2 x robot body radius = {side:g} m)",
                          cfg.source) from exc
    w, h = cfg.workspace_m
    limit = floor_limit(cfg)
    top = np.array([SPEED_MARGIN * top_speed(r) for r in cfg.robots])
    times = sample_times(cfg.duration_s, SAMPLE_DT_S)
    for start in range(0, len(times), _WORKSPACE_CHUNK):
        ts = times[start:start + _WORKSPACE_CHUNK]
        xi_d, xi_dot = formation.references(ts)                 # (T, n, 2) each
        outside = np.any(np.abs(xi_d) > limit, axis=2)
        if outside.any():
            k, i = (int(v[0]) for v in np.nonzero(outside))
            t, (x, y) = ts[k], xi_d[k, i]
            raise ConfigError("formation", f"robot {cfg.robots[i].name}'s reference "
                              f"({x:.3f}, {y:.3f}) m at t = {t:.2f} s is "
                              f"outside the {w:g} x {h:g} m workspace; shrink the formation "
                              "or its path", cfg.source)
        fast = np.linalg.norm(xi_dot, axis=2) > top
        if fast.any():
            k, i = (int(v[0]) for v in np.nonzero(fast))
            r = cfg.robots[i]
            raise ConfigError("formation", f"robot {r.name}'s reference moves at "
                              f"{np.linalg.norm(xi_dot[k, i]):.3g} m/s at t = {ts[k]:.2f} s, "
                              f"but the robot reaches {top_speed(r):.2f} m/s (max wheel speed x "
                              f"wheel radius) and the reference may use at most "
                              f"{SPEED_MARGIN:.0%} of it ({top[i]:.3g} m/s); slow the "
                              "formation's rates or shrink it", cfg.source)


def check_perturbations(cfg: ExperimentConfig) -> None:
    """A perturbation's point lies on the floor: elsewhere the robot drives off it and the
    consensus drags the others after it."""
    lists = [("perturbations", cfg.perturbations)]
    lists += [(f"variants[{k}].perturbations", v.perturbations) for k, v in enumerate(cfg.variants)
              if v.perturbations is not cfg.perturbations]
    limit, (w, h) = floor_limit(cfg), cfg.workspace_m
    for key, perts in lists:
        for i, p in enumerate(perts):
            if np.any(np.abs(np.asarray(p.reference)) > limit):
                x, y = p.reference
                raise ConfigError(f"{key}[{i}].reference", f"({x:g}, {y:g}) m is outside the "
                                  f"{w:g} x {h:g} m workspace (|x| <= {limit[0]:.3g}, |y| <= "
                                  f"{limit[1]:.3g} m after the robot body radius)", cfg.source)


def graph_key(cfg: ExperimentConfig, k: int) -> str:
    """The key that set run k's graph: its variant's, else the controller's."""
    ctrl = cfg.controller
    section = "controller"
    if cfg.variants and cfg.variants[k].given:
        section, ctrl = f"variants[{k}]", cfg.variants[k]
    name = "adjacency" if ctrl.adjacency is not None else \
        "edges" if ctrl.edges is not None else "topology"
    return f"{section}.{name}"


def check_sampled_loop(cfg: ExperimentConfig) -> None:
    """The loop at the camera's rate, with its latency and one frame of delay, is stable,
    in both stages (stage 1 runs with its own gain, stages.converge_alpha)."""
    for k, run in enumerate(cfg.runs()):
        lap = build_topology(run).laplacian(sparse=False) if run.controller.consensus else None
        period, latency = 1.0 / run.camera.fps, run.camera.latency_s
        try:
            check_sampled(lap, run.controller.alpha, period, latency, graph_key=graph_key(cfg, k))
        except ConfigError as exc:
            raise ConfigError(exc.key, exc.reason, cfg.source) from exc
        gain = run.stages.converge_alpha
        try:
            check_sampled(lap, gain, period, latency)
        except ConfigError as exc:
            # α passed with this graph: the stage's gain is the value to change.
            raise ConfigError("stages.converge_alpha", f"stage 1 runs with the gain {gain:g}: "
                              f"{exc.reason}; lower the stage's gain", cfg.source) from exc


def check_markers(cfg: ExperimentConfig) -> None:
    name = cfg.camera.dictionary
    code = getattr(cv2.aruco, name, None)
    if not name.startswith("DICT_") or not isinstance(code, int):
        raise ConfigError("camera.dictionary", f"{name!r} is not an OpenCV ArUco dictionary "
                          "(e.g. DICT_4X4_50)", cfg.source)
    size = cv2.aruco.getPredefinedDictionary(code).bytesList.shape[0]
    for i, r in enumerate(cfg.robots):
        if r.marker_id >= size:
            raise ConfigError(f"robots[{i}].marker_id", f"marker {r.marker_id} does not exist in "
                              f"{name} (ids 0..{size - 1}), so it can never be rendered or seen",
                              cfg.source)


def check_ports(cfg: ExperimentConfig, simulated: bool) -> None:
    names = {r.name for r in cfg.robots}
    for i, r in enumerate(cfg.robots):
        key, url = f"robots[{i}].port", r.port
        if url.startswith("sim://"):
            target = url.removeprefix("sim://").split("?", 1)[0]
            if not simulated:
                raise ConfigError(key, f"{url} is a simulated robot; use `mitotiani sim` or give "
                                  "the robot's serial port (e.g. /dev/rfcomm0, COM5)", cfg.source)
            if target not in names:
                raise ConfigError(key, f"{url}: no simulated robot named {target!r} (robots are "
                                  f"{', '.join(sorted(names))})", cfg.source)
        elif simulated and not url.startswith("socket://"):
            raise ConfigError(key, f"{url} is not a simulated port; in simulation use "
                              f"sim://{r.name} (or socket:// for a simulator in another process)",
                              cfg.source)
        elif url.startswith("/") and not os.path.exists(url):
            raise ConfigError(key, f"port {url} does not exist: is the robot paired and bound "
                              "(sudo rfcomm bind <n> <bt-address>)?", cfg.source)
        elif url.upper().startswith("COM") and sys.platform.startswith("win"):
            from serial.tools import list_ports
            if url.upper() not in {p.device.upper() for p in list_ports.comports()}:
                raise ConfigError(key, f"port {url} does not exist", cfg.source)


def check_calibration(cfg: ExperimentConfig):
    """The calibration files read as such (the markers' against the robots), and the frame
    size is the calibrated one (the lens model is only valid at that size); returns the
    intrinsics (or None)."""
    from mitotiani.vision import CameraPose, Intrinsics, VisionError
    cam = cfg.camera
    loaded = {}
    for key, path, load in (("intrinsics", cam.intrinsics, Intrinsics.load),
                            ("floor", cam.floor, CameraPose.load)):
        if path is None:
            continue
        if not Path(path).is_file():
            raise ConfigError(f"camera.{key}", f"file {path} does not exist", cfg.source)
        try:
            loaded[key] = load(path)
        except VisionError as exc:
            raise ConfigError(f"camera.{key}", str(exc), cfg.source) from exc
    config_placements(cfg)
    intr = loaded.get("intrinsics")
    if intr is not None and (cam.width, cam.height) != (intr.width, intr.height):
        raise ConfigError("camera.width", f"{cam.width}x{cam.height} is not the resolution "
                          f"{cam.intrinsics} was calibrated at ({intr.width}x{intr.height}); set "
                          "camera.width and camera.height to it or calibrate again", cfg.source)
    return intr


def check_recorded_source(cfg: ExperimentConfig, intrinsics) -> None:
    """A video file or image folder gives a first frame, of the calibrated size."""
    from mitotiani.vision import VisionError, open_source
    cam = cfg.camera
    if cam.source.isdigit() or cam.source.startswith("/dev/"):
        return                          # a live camera is opened with the session
    try:
        source = open_source(cam.source, cam.fps)
        try:
            frame = source.read()
        finally:
            source.close()
    except VisionError as exc:
        raise ConfigError("camera.source", str(exc), cfg.source) from exc
    if frame is None:
        raise ConfigError("camera.source", f"{cam.source} holds no frame OpenCV can read",
                          cfg.source)
    h, w = frame.image.shape[:2]
    if intrinsics is not None and (w, h) != (intrinsics.width, intrinsics.height):
        raise ConfigError("camera.source", f"{cam.source} has {w}x{h} frames but "
                          f"{cam.intrinsics} was calibrated at {intrinsics.width}x"
                          f"{intrinsics.height}", cfg.source)


def check_camera(cfg: ExperimentConfig, simulated: bool) -> None:
    cam = cfg.camera
    if simulated:
        if cam.source != "sim":
            raise ConfigError("camera.source", f"{cam.source!r}: a simulated run renders its own "
                              "frames; set camera.source = \"sim\"", cfg.source)
        check_calibration(cfg)
        return
    if cam.source == "sim":
        raise ConfigError("camera.source", "\"sim\" is the simulated camera; give a device "
                          "index (\"0\"), a device path or a video file", cfg.source)
    if not cam.source.isdigit() and not Path(cam.source).exists():
        raise ConfigError("camera.source", f"{cam.source} does not exist", cfg.source)
    if cam.floor is None:
        raise ConfigError("camera.floor", "a real camera needs a floor calibration "
                          "(`mitotiani calibrate floor`)", cfg.source)
    check_recorded_source(cfg, check_calibration(cfg))


def check_config(cfg: ExperimentConfig, simulated: bool = True) -> None:
    """Every check, for every run of the config; raises the first ConfigError found."""
    check_markers(cfg)
    check_ports(cfg, simulated)
    check_camera(cfg, simulated)
    check_workspace_fits(cfg)
    check_formation(cfg)
    check_perturbations(cfg)
    for run in cfg.runs():
        build_controller(run)
    check_sampled_loop(cfg)
