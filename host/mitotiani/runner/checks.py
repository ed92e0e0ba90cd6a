"""Checks of a parsed config that need the rest of the system: the controller's stability,
the formation's geometry against the robots and the workspace, the camera's dictionary and
the ports. All run before anything moves; each error names the config key at fault."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import cv2
import numpy as np

from mitotiani.config import ConfigError, ExperimentConfig
from mitotiani.control.formation import check_spacing, sample_times
from mitotiani.runner.build import build_controller, build_formation

# Random starts are drawn with rejection sampling; beyond this share of the free area
# covered by robot footprints (squares of side 2 r) sampling stalls, so refuse earlier.
MAX_START_COVERAGE = 0.35
SAMPLE_DT_S = 0.05
_WORKSPACE_CHUNK = 20_000     # sample times per chunk of the workspace check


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


def check_formation(cfg: ExperimentConfig) -> None:
    """Robots never on (or too near) the same point and never outside the workspace."""
    formation = build_formation(cfg)
    side = 2 * body_radius(cfg)
    try:
        check_spacing(formation, side, horizon_s=cfg.duration_s, dt_s=SAMPLE_DT_S)
    except ConfigError as exc:
        raise ConfigError("formation", f"{exc.reason} (2 x robot body radius = {side:g} m)",
                          cfg.source) from exc
    w, h = cfg.workspace_m
    limit = np.array([w / 2, h / 2]) - side / 2
    times = sample_times(cfg.duration_s, SAMPLE_DT_S)
    for start in range(0, len(times), _WORKSPACE_CHUNK):
        ts = times[start:start + _WORKSPACE_CHUNK]
        xi_d, _ = formation.references(ts)                      # (T, n, 2)
        outside = np.any(np.abs(xi_d) > limit, axis=2)
        if outside.any():
            k, i = (int(v[0]) for v in np.nonzero(outside))
            t, (x, y) = ts[k], xi_d[k, i]
            raise ConfigError("formation", f"robot {cfg.robots[i].name}'s reference "
                              f"({x:.3f}, {y:.3f}) m at t = {t:.2f} s is "
                              f"outside the {w:g} x {h:g} m workspace; shrink the formation "
                              "or its path", cfg.source)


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


def check_camera(cfg: ExperimentConfig, simulated: bool) -> None:
    cam = cfg.camera
    for key, path in (("camera.intrinsics", cam.intrinsics), ("camera.floor", cam.floor)):
        if path is not None and not Path(path).is_file():
            raise ConfigError(key, f"file {path} does not exist", cfg.source)
    if simulated:
        if cam.source != "sim":
            raise ConfigError("camera.source", f"{cam.source!r}: a simulated run renders its own "
                              "frames; set camera.source = \"sim\"", cfg.source)
        return
    if cam.source == "sim":
        raise ConfigError("camera.source", "\"sim\" is the simulated camera; give a device "
                          "index (\"0\"), a device path or a video file", cfg.source)
    if not cam.source.isdigit() and not Path(cam.source).exists():
        raise ConfigError("camera.source", f"{cam.source} does not exist", cfg.source)
    if cam.floor is None:
        raise ConfigError("camera.floor", "a real camera needs a floor calibration "
                          "(`mitotiani calibrate floor`)", cfg.source)


def check_config(cfg: ExperimentConfig, simulated: bool = True) -> None:
    """Every check, for every run of the config; raises the first ConfigError found."""
    check_markers(cfg)
    check_ports(cfg, simulated)
    check_camera(cfg, simulated)
    check_workspace_fits(cfg)
    check_formation(cfg)
    for run in cfg.runs():
        build_controller(run)
