"""The session of a real run: a real camera (or video) through the vision package's frame
source and localizer, and threaded serial links to the robots; wall-clock time."""
from __future__ import annotations

import numpy as np

from mitotiani.config.markers import config_placements
from mitotiani.links.fleet import LinkManager
from mitotiani.runner.config import ConfigError, ExperimentConfig
from mitotiani.runner.suite import Session
from mitotiani.vision import (CameraPose, CameraSource, Intrinsics, Localizer, PlaneMapping,
                              VisionError, open_source)


def plane_mapping(cfg: ExperimentConfig) -> PlaneMapping:
    cam = cfg.camera
    if cam.intrinsics is None or cam.floor is None:
        raise ConfigError("camera.intrinsics" if cam.intrinsics is None else "camera.floor",
                          "a real camera needs both calibration files", cfg.source)
    loaded = {}
    for key, path, load in (("intrinsics", cam.intrinsics, Intrinsics.load),
                            ("floor", cam.floor, CameraPose.load)):
        try:
            loaded[key] = load(path)
        except VisionError as exc:
            raise ConfigError(f"camera.{key}", str(exc), cfg.source) from exc
    return PlaneMapping(loaded["intrinsics"], loaded["floor"])


def check_delivered_size(source: CameraSource, intrinsics: Intrinsics, config: str) -> None:
    """Refuse a live camera that delivers another size than the calibrated one (it may
    ignore camera.width/height): found now, not on the first frame with robots connected."""
    if source.size != (intrinsics.width, intrinsics.height):
        w, h = source.size
        raise ConfigError("camera.width", f"the camera delivers {w}x{h} frames, not the "
                          f"{intrinsics.width}x{intrinsics.height} it was calibrated at; "
                          "choose a size it supports and calibrate at that size", config)


def make_localizer(cfg: ExperimentConfig, mapping) -> Localizer:
    geo = [r.description.geometry for r in cfg.robots]
    return Localizer(mapping, [r.marker_id for r in cfg.robots],
                     marker_height_m=float(np.mean([g.height_m for g in geo])),
                     marker_size_m=float(np.mean([g.marker_size_m for g in geo])),
                     dictionary=cfg.camera.dictionary, placements=config_placements(cfg))


def localizer_observer(localizer: Localizer):
    def observe(stamp, frame):
        res = localizer.update(frame)
        return res.poses, res.valid
    return observe


def projector(mapping):
    def project(xy: np.ndarray, z: float) -> np.ndarray:
        return mapping.project(np.column_stack([xy, np.full(len(xy), z)]))
    return project


def open_real_session(run: ExperimentConfig, starts: np.ndarray) -> Session:
    """Open the camera, connect and configure every robot; raises before anything moves."""
    mapping = plane_mapping(run)
    cam = run.camera
    try:
        source = (CameraSource(int(cam.source) if cam.source.isdigit() else cam.source,
                               cam.width, cam.height, cam.fps, latency_s=cam.latency_s)
                  if cam.source.isdigit() or cam.source.startswith("/dev/")
                  else open_source(cam.source, cam.fps))
    except VisionError as exc:
        raise ConfigError("camera.source", str(exc), run.source) from exc
    if isinstance(source, CameraSource):
        try:
            check_delivered_size(source, mapping.intrinsics, run.source)
        except ConfigError:
            source.close()
            raise
    links = LinkManager(run.robots)
    try:
        links.connect_all(threaded=True)
        links.configure_all()
    except Exception:
        links.close()
        source.close()
        raise

    def close() -> None:
        links.close()
        source.close()

    return Session(source=source, observe=localizer_observer(make_localizer(run, mapping)),
                   links=links, lockstep=False, project=projector(mapping), close=close,
                   mode={"mode": "real", "camera": cam.source,
                         "starts": "where the robots stand (random starts are simulation only)"})
