"""Calibrate the overhead camera: lens intrinsics from a ChArUco board, pose over the floor,
and where each robot's marker sits on its body.

`mitotiani calibrate board` writes a printable board, `camera` calibrates the intrinsics
from views of it, `floor` the camera's pose from markers/points at known positions,
`markers` drives each robot of a config (spin in place, short line) and writes the
markers' placements (docs/vision.md)."""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import cv2
import numpy as np

from mitotiani.cli.main import CommandError
from mitotiani.vision import Intrinsics, VisionError
from mitotiani.vision.calibration import (BoardSpec, calibrate_charuco, calibrate_floor,
                                          floor_correspondences, intrinsics_for,
                                          load_floor_points)
from mitotiani.vision.sources import ImageFolderSource

RMS_WARN_PX = 1.0


def _squares(text: str) -> tuple[int, int]:
    try:
        x, y = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected COLSxROWS like 7x5, got {text!r}") from None
    return x, y


def _board_args(p: argparse.ArgumentParser) -> None:
    d = BoardSpec()
    p.add_argument("--squares", type=_squares, default=(d.squares_x, d.squares_y),
                   help=f"board squares COLSxROWS (default {d.squares_x}x{d.squares_y})")
    p.add_argument("--square-m", type=float, default=d.square_m,
                   help=f"measured side of a printed square in metres (default {d.square_m})")
    p.add_argument("--marker-m", type=float, default=d.marker_m,
                   help=f"measured side of a printed marker in metres (default {d.marker_m})")
    p.add_argument("--dictionary", default=d.dictionary, help=f"ArUco dictionary (default {d.dictionary})")


def _spec(args) -> BoardSpec:
    return BoardSpec(args.squares[0], args.squares[1], args.square_m, args.marker_m, args.dictionary)


def register(subparsers) -> None:
    parser = subparsers.add_parser("calibrate", help="calibrate the overhead camera",
                                   description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", metavar="WHAT", required=True)

    board = sub.add_parser("board", help="write a printable ChArUco board image")
    _board_args(board)
    board.add_argument("--out", required=True, type=Path, help="image file (.png)")
    board.add_argument("--px-per-square", type=int, default=200)
    board.set_defaults(func=_board)

    cam = sub.add_parser("camera", help="intrinsics from a folder of ChArUco board views")
    _board_args(cam)
    cam.add_argument("--images", required=True, type=Path, help="folder of board images")
    cam.add_argument("--out", required=True, type=Path, help="camera.yaml (OpenCV FileStorage)")
    cam.set_defaults(func=_camera)

    floor = sub.add_parser("floor", help="camera pose from markers/points at known positions")
    floor.add_argument("--camera", required=True, type=Path, help="camera.yaml from `calibrate camera`")
    floor.add_argument("--image", required=True, type=Path, help="an image from the mounted camera")
    floor.add_argument("--points", required=True, type=Path, help="points.toml (see docs/vision.md)")
    floor.add_argument("--out", required=True, type=Path, help="floor.yaml (OpenCV FileStorage)")
    floor.set_defaults(func=_floor)

    markers = sub.add_parser("markers", help="each robot's marker placement, from a spin and a line",
                             description="Drive each robot of the config in turn (spin in place, "
                             "then a short straight line) and write where its marker sits on it.")
    markers.add_argument("--config", required=True, type=Path,
                         help="experiment TOML: real robots and camera, or camera.source = \"sim\"")
    markers.add_argument("--out", type=Path, help="markers.toml to write (default: the config's "
                         "camera.markers, else markers.toml beside the config)")
    markers.set_defaults(func=_markers)


def _board(args) -> int:
    if args.px_per_square < 2:        # the margin is half a square: at least one pixel
        raise CommandError(f"--px-per-square must be >= 2 pixels, got {args.px_per_square}")
    try:
        image = _spec(args).image(args.px_per_square, margin_px=args.px_per_square // 2)
    except VisionError as exc:
        raise CommandError(str(exc)) from exc
    if not cv2.imwrite(str(args.out), image):
        raise CommandError(f"cannot write {args.out}")
    print(f"wrote {args.out}: print it at 100 % scale, then measure a square and a marker "
          "and pass them as --square-m and --marker-m")
    return 0


def _camera(args) -> int:
    try:
        source = ImageFolderSource(args.images)
        result = calibrate_charuco((f.image for f in source), _spec(args))
    except VisionError as exc:
        raise CommandError(str(exc)) from exc
    intr = result.intrinsics
    intr.save(args.out)
    print(f"used {result.views_used} views ({result.views_rejected} without enough board corners)")
    print(f"fx {intr.K[0, 0]:.1f} fy {intr.K[1, 1]:.1f} cx {intr.K[0, 2]:.1f} cy {intr.K[1, 2]:.1f} px; "
          f"dist {np.array2string(intr.dist, precision=4)}; reprojection RMS {intr.rms_px:.3f} px")
    if intr.rms_px > RMS_WARN_PX:
        print(f"warning: RMS above {RMS_WARN_PX} px: check --square-m/--marker-m and image sharpness")
    print(f"wrote {args.out}")
    return 0


def _floor(args) -> int:
    try:
        intr = Intrinsics.load(args.camera)
        image = cv2.imread(str(args.image), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise VisionError(f"cannot read image {args.image}: missing or not an image")
        intrinsics_for(image.shape[::-1], intr)
        points = load_floor_points(args.points)
        pix, world, missing = floor_correspondences(image, points)
        if missing:
            print(f"warning: markers {missing} listed in {args.points} were not found in the image")
        pose = calibrate_floor(intr, pix, world)
    except VisionError as exc:
        raise CommandError(str(exc)) from exc
    pose.save(args.out)
    x, y, z = pose.position
    print(f"{len(pix)} points; camera at x {x:.3f} y {y:.3f} z {z:.3f} m; "
          f"reprojection RMS {pose.rms_px:.3f} px")
    if pose.rms_px > RMS_WARN_PX:
        print(f"warning: RMS above {RMS_WARN_PX} px: check the positions in {args.points}")
    print(f"wrote {args.out}")
    return 0


def _markers_config(path: Path):
    """The config to drive, without any marker placement (the drive measures the markers
    themselves), whether it is simulated, and the file it names (None: it names none)."""
    from mitotiani.runner.checks import check_config
    from mitotiani.runner.config import ConfigError, parse_config, read_toml
    try:
        data, source, base = read_toml(path)
        cfg = parse_config(data, source, base)
        named = Path(cfg.camera.markers) if cfg.camera.markers else None
        base = Path(base)
        cfg = dataclasses.replace(cfg, camera=dataclasses.replace(cfg.camera, markers=None))
        simulated = cfg.camera.source == "sim"
        if not (simulated or cfg.camera.source.isdigit() or cfg.camera.source.startswith("/dev/")):
            raise ConfigError("camera.source", f"{cfg.camera.source!r} is a recording: the drive "
                              "watches the robots as they move, give the live camera (a device "
                              "index \"0\" or path /dev/video0)", cfg.source)
        check_config(cfg, simulated=simulated)
    except ConfigError as exc:
        raise CommandError(str(exc)) from exc
    return cfg, simulated, named, base


def _markers_row(drive, robot, drawn: dict | None) -> str:
    if drive.error is not None:
        return f"{drive.name:>8s}  failed: {drive.error}"
    e = drive.estimate
    row = (f"{drive.name:>8s} {robot.marker_id:6d} {e.dx_m * 1e3:8.2f} {e.dy_m * 1e3:8.2f} "
           f"{math.degrees(e.rotation_rad):8.2f} {e.spin_rad / (2 * math.pi):6.2f} "
           f"{e.spin_rms_m * 1e3:6.2f} {e.line_m * 1e3:6.0f}")
    if drawn is not None:                    # simulation: the placement the fleet drew
        (dx, dy), rot = drawn["marker_offset_m"], drawn["marker_rotation_rad"]
        row += (f"   drawn {dx * 1e3:6.2f} {dy * 1e3:6.2f} {math.degrees(rot):6.2f}: off "
                f"{math.hypot(e.dx_m - dx, e.dy_m - dy) * 1e3:.2f} mm "
                f"{abs(math.degrees(math.remainder(e.rotation_rad - rot, 2 * math.pi))):.2f} deg")
    return row


def _markers(args) -> int:
    from mitotiani.config import ConfigError
    from mitotiani.config.markers import markers_text
    from mitotiani.links.errors import LinkError
    from mitotiani.runner.marker_drive import MarkerDrive, MarkerDriveError
    from mitotiani.runner.starts import random_starts
    cfg, simulated, named, base = _markers_config(args.config)
    out = args.out or named or base / "markers.toml"
    if simulated:
        from mitotiani.simulator import load_simulator
        open_session = load_simulator().open_session
    else:
        from mitotiani.runner.real import open_real_session as open_session
    print(f"mitotiani calibrate markers: {cfg.n} robot(s) in turn spin in place, then drive a "
          "short line; the others stand still. Ctrl-C stops every robot.", file=sys.stderr)
    try:
        session = open_session(cfg, random_starts(cfg))
    except (ConfigError, LinkError) as exc:
        raise CommandError(str(exc)) from exc
    builds = session.mode.get("builds")
    print(f"{'robot':>8s} {'marker':>6s} {'dx mm':>8s} {'dy mm':>8s} {'rot deg':>8s} {'turns':>6s} "
          f"{'rms mm':>6s} {'line':>6s}")

    def row(drive) -> None:
        k = len(done)
        done.append(drive)
        robot = cfg.robots[k]
        e = drive.estimate
        if e is not None and math.hypot(e.dx_m, e.dy_m) > robot.description.geometry.body_radius_m:
            drive.error = (f"the marker came out {math.hypot(e.dx_m, e.dy_m) * 1e3:.0f} mm from the axle, "
                           "off the robot: check that the marker id is this robot's and repeat")
        print(_markers_row(drive, robot, builds[k] if builds else None), flush=True)

    done: list = []
    try:
        MarkerDrive(cfg, session, on_robot=row).run()
    except (MarkerDriveError, LinkError, VisionError) as exc:
        raise CommandError(f"{exc} (every robot was stopped)") from exc
    finally:
        session.close()
    failed = [d.name for d in done if d.error is not None]
    if failed:
        raise CommandError(f"no placement for {', '.join(failed)} (see above); nothing written")
    text = markers_text([(r.name, r.marker_id, *d.estimate.placement) for r, d in zip(cfg.robots, done)])
    try:
        out.write_text(text)
    except OSError as exc:
        raise CommandError(f"cannot write {out}: {exc.strerror}") from exc
    print(f"wrote {out}")
    if named is None or named.resolve() != out.resolve():
        print(f"the localizer reads it once the config names it: markers = \"{out}\" under "
              f"[camera] in {args.config}", file=sys.stderr)
    return 0
