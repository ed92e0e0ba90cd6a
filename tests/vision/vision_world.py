"""Helpers shared by the vision tests (imported by name: test folders are not packages)."""
from __future__ import annotations

import numpy as np

from mitotiani.vision import Localizer, LocalizerSettings


def make_localizer(mapping, robot, ids, **settings) -> Localizer:
    return Localizer(mapping, ids, marker_height_m=robot.geometry.height_m,
                     marker_size_m=robot.geometry.marker_size_m,
                     settings=LocalizerSettings(**settings))


def spread_poses(rng: np.random.Generator, n: int, min_gap_m: float = 0.2,
                 half_x: float = 1.95, half_y: float = 1.05) -> np.ndarray:
    """n random poses inside the workspace with bodies not overlapping."""
    out: list[np.ndarray] = []
    while len(out) < n:
        p = np.array([rng.uniform(-half_x, half_x), rng.uniform(-half_y, half_y),
                      rng.uniform(-np.pi, np.pi)])
        if all(np.hypot(*(p[:2] - q[:2])) >= min_gap_m for q in out):
            out.append(p)
    return np.array(out)


def angle_error(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


def board_views(renderer, spec, n: int, rng: np.random.Generator, px_per_square: int = 40):
    """n views of a ChArUco board held 0.9-1.3 m under the camera, tilted up to ~30 deg."""
    import cv2
    tex = spec.image(px_per_square=px_per_square)
    texel = spec.square_m / px_per_square
    size = np.array([tex.shape[1], tex.shape[0], 0]) * texel
    face_up = np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]])
    cam_z = renderer.camera.position[2]
    views = []
    for _ in range(n):
        tilt = cv2.Rodrigues(np.r_[rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.4, 0.4)])[0]
        R = tilt @ face_up
        # Spread the views over the whole field of view: corners pin the distortion.
        depth = rng.uniform(0.9, 1.3)
        reach = np.maximum(np.array([0.84, 0.46]) * depth - size[:2] / 4, 0.0)  # partly out: fine
        centre = np.r_[rng.uniform(-1, 1, 2) * reach, cam_z - depth]
        views.append(renderer.render_plane(tex, texel, R, centre - R @ (size / 2)))
    return views


def floor_mat(renderer, markers, dictionary, texel_m: float = 0.002):
    """A frame of flat markers (FloorMarker, theta a multiple of 90 deg) on the floor."""
    import cv2
    w_m, h_m = 4.6, 2.8
    tex = np.full((int(h_m / texel_m), int(w_m / texel_m)), 200, np.uint8)
    for m in markers:
        side = int(round(m.size_m / texel_m))
        img = cv2.aruco.generateImageMarker(dictionary, m.marker_id, side)
        img = np.rot90(img, k=int(round(m.theta_rad / (np.pi / 2))) % 4)
        img = cv2.copyMakeBorder(img, side // 6, side // 6, side // 6, side // 6,
                                 cv2.BORDER_CONSTANT, value=255)
        c, r = (m.x + w_m / 2) / texel_m, (h_m / 2 - m.y) / texel_m
        r0, c0 = int(round(r - img.shape[0] / 2)), int(round(c - img.shape[1] / 2))
        tex[r0:r0 + img.shape[0], c0:c0 + img.shape[1]] = img
    R = np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]])
    return renderer.render_plane(tex, texel_m, R, np.array([-w_m / 2, h_m / 2, 0.0]))


def cover_marker_corner(image, renderer, pose, corner: int = 0, radius_px: float = 5.0,
                        grey: int = 255) -> np.ndarray:
    """Paint a disc over one marker corner of the robot at pose (3,), in place: a sticker,
    a cable or a finger. Detection loses the marker's square outline; the middle of its
    four edges stays visible."""
    import cv2
    px = renderer.project(renderer.marker_corners_world(pose).reshape(-1, 3))[corner]
    cv2.circle(image, tuple(int(v) for v in np.round(px * 16)), int(round(radius_px * 16)), grey,
               -1, cv2.LINE_AA, shift=4)
    return image
