"""Localization time per 1280x720 frame and accuracy, on rendered frames of moving robots.

Baseline: OpenCV's ArucoDetector with default parameters on every full frame (corners
only, no pose: the cheapest thing a user could call). Measured on the same frames in the
same run, interleaved, best of several rounds (the least disturbed by other processes;
the median is printed too). Also: our detector on full frames, our ROI path without edge
refinement, and the renderer's own cost per frame.

    .venv/bin/python benchmarks/vision_localize.py [--frames 90] [--rounds 5] [--threads 1]

OpenCV runs on one thread by default here (--threads 1): per-core cost, as DESIGN §6 quotes
it. Times are CPU time of this process (time.process_time), which other processes on a
shared machine disturb far less than wall time; wall-time ratios are printed as well.
"""
from __future__ import annotations

import argparse
import statistics
import time

import cv2
import numpy as np

from mitotiani.robot import load_robot
from mitotiani.vision import (CameraPose, Frame, Intrinsics, Localizer, LocalizerSettings,
                              PlaneMapping, marker_poses)
from mitotiani_sim.camera import CameraModel, Renderer

FPS = 30.0


def trajectories(n: int, frames: int) -> np.ndarray:
    """(frames, n, 3): robots on a grid, each circling at 0.3 m/s, headings along motion."""
    cols = int(np.ceil(np.sqrt(n * 16 / 9)))
    rows = int(np.ceil(n / cols))
    gx, gy = np.meshgrid(np.linspace(-1.6, 1.6, cols), np.linspace(-0.8, 0.8, rows))
    base = np.c_[gx.ravel(), gy.ravel()][:n]
    t = np.arange(frames)[:, None] / FPS
    a = 1.5 * t + np.arange(n)  # 0.2 m radius at 1.5 rad/s
    xy = base + 0.2 * np.stack([np.cos(a), np.sin(a)], axis=-1)
    return np.concatenate([xy, np.angle(np.exp(1j * (a + np.pi / 2)))[..., None]], axis=-1)


def per_frame_ms(fn, images) -> tuple[float, float]:
    """(CPU ms, wall ms) per frame."""
    c0, w0 = time.process_time(), time.perf_counter()
    for k, img in enumerate(images):
        fn(k, img)
    n = len(images)
    return (time.process_time() - c0) / n * 1e3, (time.perf_counter() - w0) / n * 1e3


def errors(est: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pos = np.hypot(est[..., 0] - truth[..., 0], est[..., 1] - truth[..., 1]).ravel() * 1e3
    head = np.degrees(np.abs(np.angle(np.exp(1j * (est[..., 2] - truth[..., 2]))))).ravel()
    return pos, head


def run(n: int, frames: int, rounds: int, robot, camera, mapping) -> None:
    renderer = Renderer(camera, range(n), robot=robot, seed=n)
    truth = trajectories(n, frames)
    t0 = time.process_time()
    images = [renderer.render(p, range(n)) for p in truth]
    render_ms = (time.process_time() - t0) / frames * 1e3
    g = robot.geometry
    default = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))

    def localizer(use_roi: bool = True, refine: bool = True) -> Localizer:
        return Localizer(mapping, range(n), marker_height_m=g.height_m, marker_size_m=g.marker_size_m,
                         settings=LocalizerSettings(use_roi=use_roi, refine=refine))

    variants = {"ours_full": (False, False), "ours_roi_detect": (True, False), "ours_roi": (True, True)}
    times = {"default": [], **{k: [] for k in variants}}
    for _ in range(rounds):
        times["default"].append(per_frame_ms(lambda k, img: default.detectMarkers(img), images))
        for name, (use_roi, refine) in variants.items():
            loc = localizer(use_roi, refine)
            times[name].append(per_frame_ms(lambda k, img: loc.update(Frame(k / FPS, img)), images))
    best = {k: min(c for c, _ in v) for k, v in times.items()}
    wall = {k: statistics.median(w for _, w in v) for k, v in times.items()}

    # Accuracy: raw marker poses (this frame's detection) and filtered poses.
    loc = localizer(True)
    raw, filt, measured = [], [], 0
    for k, img in enumerate(images):
        res = loc.update(Frame(k / FPS, img))
        raw.append(res.raw)
        filt.append(res.poses)
        measured += int(res.measured.sum())
    raw_pos, raw_head = errors(np.array(raw), truth)
    f_pos, f_head = errors(np.array(filt)[10:], truth[10:])
    base_est = []
    for img in images:
        corners, ids, _ = default.detectMarkers(img)
        est = np.full((n, 3), np.nan)
        if ids is not None and len(ids):
            ids = np.asarray(ids).ravel()
            keep = ids < n
            est[ids[keep]] = marker_poses(np.asarray(corners).reshape(-1, 4, 2)[keep], mapping, g.height_m)
        base_est.append(est)
    b_pos, b_head = errors(np.array(base_est), truth)

    print(f"\n== {n} robots, {frames} frames 1280x720, CPU ms/frame best of {rounds} rounds "
          f"(wall-time median in brackets) ==")
    print(f"render (simulator camera)               {render_ms:7.3f} ms CPU  ({render_ms / 5.0:.2f} x the 5 ms budget)")
    labels = {"default": "baseline ArucoDetector, default params",
              "ours_full": "ours, full-frame detection every frame",
              "ours_roi_detect": "ours, ROI detection (+full frame /30)",
              "ours_roi": "ours, edge tracking + ROI (+full /30)"}
    for key, label in labels.items():
        ratio, wratio = best[key] / best["default"], wall[key] / wall["default"]
        print(f"{label:39s} {best[key]:7.3f} ms ({wall[key]:7.3f})  "
              f"{ratio:.3f} x baseline = 1/{1 / ratio:.1f}  (wall 1/{1 / wratio:.1f})")
    print(f"detections accepted {measured}/{n * frames}")
    for name, pos, head in (("ours raw", raw_pos, raw_head), ("ours filtered", f_pos, f_head),
                            ("baseline corners, same plane mapping", b_pos, b_head)):
        ok = ~np.isnan(pos)
        print(f"accuracy {name:38s} position mean {np.mean(pos[ok]):.3f} mm, p95 "
              f"{np.percentile(pos[ok], 95):.3f} mm; heading mean {np.mean(head[ok]):.3f} deg "
              f"({ok.sum()} poses)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=90)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1, help="cv2.setNumThreads (0: OpenCV's default)")
    args = ap.parse_args()
    if args.threads:
        cv2.setNumThreads(args.threads)
    robot = load_robot()
    camera = CameraModel.from_config()
    mapping = PlaneMapping(Intrinsics(camera.K, camera.dist, camera.width, camera.height),
                           CameraPose(camera.rvec, camera.t))
    print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads")
    for n in (4, 16):
        run(n, args.frames, args.rounds, robot, camera, mapping)


if __name__ == "__main__":
    main()
