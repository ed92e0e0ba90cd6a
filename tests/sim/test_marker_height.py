"""A plate that is not at the height the host assumes: rendered where it really is, so the
host's plane mapping sees the perspective error, which fast mode applies analytically."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.vision import CameraPose, Intrinsics, PlaneMapping
from mitotiani_sim.camera import CameraModel, Effects, Renderer

CLEAN = Effects(blur_sigma_px=0.0, noise_sigma=0.0, vignetting=0.0, jpeg_quality=None)
POSES = np.array([[0.0, 0.0, 0.3], [1.5, 0.8, 1.0], [-1.6, -0.7, -2.0]])


@pytest.fixture(scope="module")
def camera():
    return CameraModel.from_config()


def _centres(img):
    p = cv2.aruco.DetectorParameters()
    p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), p)
    corners, ids, _ = det.detectMarkers(img)
    order = np.argsort(np.asarray(ids).ravel())
    return np.asarray(corners).reshape(-1, 4, 2)[order].mean(axis=1)


def test_plates_are_rendered_at_their_own_heights_and_seen_with_parallax(camera, robot):
    h = robot.geometry.height_m
    heights = np.array([h, h + 0.03, h - 0.02])       # exaggerated, to stand above detection noise
    r = Renderer(camera, range(3), robot=robot, effects=CLEAN, plate_heights_m=heights)
    centres = _centres(r.render(POSES, range(3)))
    truth = camera.project(r.marker_corners_world(POSES, range(3)).reshape(-1, 3)).reshape(3, 4, 2).mean(axis=1)
    assert np.hypot(*(centres - truth).T).max() < 0.25
    # The host's mapping puts every plate at the description's height.
    mapping = PlaneMapping(Intrinsics(camera.K, camera.dist, camera.width, camera.height),
                           CameraPose(camera.rvec, camera.t))
    seen = mapping.to_plane(centres, h)
    expect = camera.seen_on_plane(POSES[:, :2], heights, h)
    np.testing.assert_allclose(seen, expect, atol=5e-4)
    assert np.hypot(*(seen - POSES[:, :2])[1:].T).min() > 0.01      # the error is real
    assert np.hypot(*(seen - POSES[:, :2])[0]) < 5e-4                # at the height assumed: none


def test_default_heights_render_as_before(camera, robot):
    a = Renderer(camera, range(3), robot=robot, seed=3).render(POSES, range(3))
    b = Renderer(camera, range(3), robot=robot, seed=3,
                 plate_heights_m=[robot.geometry.height_m] * 3).render(POSES, range(3))
    np.testing.assert_array_equal(a, b)


@settings(max_examples=30, deadline=None)
@given(x=st.floats(-2, 2), y=st.floats(-1.2, 1.2), dz=st.floats(-0.01, 0.01))
def test_parallax_moves_a_point_along_its_camera_ray(camera, x, y, dz):
    h = 0.1
    seen = camera.seen_on_plane(np.array([[x, y]]), np.array([h + dz]), h)[0]
    # The seen point, at the assumed height, lies on the ray through the true point.
    c = camera.position
    ray = np.array([x, y, h + dz]) - c
    off = np.r_[seen, h] - c
    np.testing.assert_allclose(np.cross(ray, off), 0.0, atol=1e-9)


def test_bad_plate_heights_are_refused_by_name(camera, robot):
    with pytest.raises(ValueError, match="plate_heights_m"):
        Renderer(camera, range(3), robot=robot, plate_heights_m=[0.1, 0.1])
    with pytest.raises(ValueError, match="plate_heights_m"):
        Renderer(camera, range(2), robot=robot, plate_heights_m=[0.1, -0.1])
