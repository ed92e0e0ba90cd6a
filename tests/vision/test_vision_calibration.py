"""Calibration round trips on rendered views: ChArUco intrinsics, floor pose, FileStorage."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.vision import CameraPose, Intrinsics, PlaneMapping, VisionError
from mitotiani.vision.calibration import (BoardSpec, FloorMarker, FloorPoints, calibrate_charuco,
                                          calibrate_floor, floor_correspondences, load_floor_points)
from mitotiani.vision.detect import dictionary_by_name
from mitotiani_sim.camera import Renderer

from vision_world import board_views, floor_mat

SPEC = BoardSpec(squares_x=9, squares_y=6, square_m=0.08, marker_m=0.06)


@pytest.fixture(scope="module")
def plain_renderer(camera, robot):
    return Renderer(camera, [], robot=robot, seed=3, supersample=2)


@pytest.fixture(scope="module")
def charuco(plain_renderer):
    return calibrate_charuco(board_views(plain_renderer, SPEC, 14, np.random.default_rng(4)), SPEC)


def pixel_grid(camera, step=40):
    u, v = np.meshgrid(np.arange(0, camera.width, step), np.arange(0, camera.height, step))
    return np.c_[u.ravel(), v.ravel()].astype(float)


def test_charuco_calibration_recovers_the_lens(charuco, camera):
    intr = charuco.intrinsics
    assert charuco.views_used == 14 and intr.rms_px < 0.2
    np.testing.assert_allclose(intr.K, camera.K, rtol=0.005, atol=1.0)
    # Distortion coefficients trade off against each other; what matters is where every
    # pixel's ray goes: compare the undistorted positions over the whole image.
    truth = PlaneMapping(Intrinsics(camera.K, camera.dist, camera.width, camera.height),
                         CameraPose(np.zeros(3), np.array([0.0, 0.0, -1.0])))
    est = PlaneMapping(intr, CameraPose(np.zeros(3), np.array([0.0, 0.0, -1.0])))
    px = pixel_grid(camera)
    ray_err_px = np.hypot(*((est.to_plane(px, 0.0) - truth.to_plane(px, 0.0)) * camera.K[0, 0]).T)
    # Sub-pixel on average (the residual trades off against the views' poses, and the
    # floor calibration absorbs it); a wrong distortion model is tens of pixels off.
    assert ray_err_px.mean() < 1.0 and ray_err_px.max() < 2.0


def test_intrinsics_and_pose_survive_filestorage(tmp_path, charuco):
    charuco.intrinsics.save(tmp_path / "camera.yaml")
    back = Intrinsics.load(tmp_path / "camera.yaml")
    np.testing.assert_array_equal(back.K, charuco.intrinsics.K)
    np.testing.assert_array_equal(back.dist, charuco.intrinsics.dist)
    assert (back.width, back.height) == (charuco.intrinsics.width, charuco.intrinsics.height)
    pose = CameraPose(np.array([0.1, -0.2, 3.0]), np.array([0.01, 0.02, 2.5]), 0.3)
    pose.save(tmp_path / "floor.yaml")
    again = CameraPose.load(tmp_path / "floor.yaml")
    np.testing.assert_array_equal(again.rvec, pose.rvec)
    np.testing.assert_array_equal(again.tvec, pose.tvec)


FLOOR_MARKERS = tuple(FloorMarker(i, x, y, th, 0.16) for i, (x, y, th) in enumerate(
    [(-1.8, 0.9, 0), (0.0, 0.95, np.pi / 2), (1.8, 0.9, np.pi), (-1.8, -0.9, 0),
     (0.0, -0.95, -np.pi / 2), (1.8, -0.9, 0), (-0.9, 0.0, 0), (0.9, 0.0, np.pi)]))


def test_floor_calibration_recovers_the_camera_pose(plain_renderer, camera, charuco, robot):
    image = floor_mat(plain_renderer, FLOOR_MARKERS, dictionary_by_name("DICT_4X4_50"))
    points = FloorPoints("DICT_4X4_50", FLOOR_MARKERS, np.zeros((0, 2)), np.zeros((0, 3)))
    pix, world, missing = floor_correspondences(image, points)
    assert missing == [] and len(pix) == 4 * len(FLOOR_MARKERS)
    pose = calibrate_floor(charuco.intrinsics, pix, world)
    assert pose.rms_px < 0.5
    assert np.linalg.norm(pose.position - camera.position) < 0.01
    rot_err = np.linalg.norm(cv2_rotation_angle(pose.R @ camera.R.T))
    assert np.degrees(rot_err) < 0.1
    # The whole chain, estimated lens + estimated pose, still puts markers at height
    # on the right spot (no parallax, no truth used).
    mapping = PlaneMapping(charuco.intrinsics, pose)
    pts = np.array([[x, y, robot.geometry.height_m] for x in (-1.9, 0, 1.9) for y in (-1.0, 0, 1.0)])
    back = mapping.to_plane(camera.project(pts), robot.geometry.height_m)
    assert np.abs(back - pts[:, :2]).max() < 0.004


def cv2_rotation_angle(R):
    import cv2
    return cv2.Rodrigues(R)[0]


def test_floor_points_file_is_checked(tmp_path):
    good = tmp_path / "points.toml"
    good.write_text('marker_size_m = 0.1\n[[marker]]\nid = 3\nx = 1.0\ny = -0.5\ntheta_deg = 90\n'
                    '[[point]]\nu = 10\nv = 20\nx = 0.0\ny = 0.0\n')
    pts = load_floor_points(good)
    assert pts.markers[0].marker_id == 3 and pts.pixels.shape == (1, 2)
    # top-right corner (+h, +h) turned 90 deg counter-clockwise -> (-h, +h)
    np.testing.assert_allclose(pts.markers[0].corners()[1, :2], [0.95, -0.45])
    twice = tmp_path / "twice.toml"
    twice.write_text('marker_size_m = 0.1\n[[marker]]\nid = 3\nx = 1\ny = 0\n[[marker]]\nid = 3\nx = 0\ny = 0\n')
    with pytest.raises(VisionError, match="listed twice"):
        load_floor_points(twice)
    with pytest.raises(VisionError, match="does not exist"):
        load_floor_points(tmp_path / "nope.toml")
    nosize = tmp_path / "nosize.toml"
    nosize.write_text('[[marker]]\nid = 1\nx = 0\ny = 0\n')
    with pytest.raises(VisionError, match="marker_size_m"):
        load_floor_points(nosize)


def test_bad_calibration_inputs_are_refused(tmp_path, camera):
    with pytest.raises(VisionError, match="does not exist"):
        Intrinsics.load(tmp_path / "missing.yaml")
    (tmp_path / "junk.yaml").write_text("not: [a matrix\n")
    with pytest.raises(VisionError):
        Intrinsics.load(tmp_path / "junk.yaml")
    intr = Intrinsics(camera.K, camera.dist, camera.width, camera.height)
    with pytest.raises(VisionError, match="on a line"):
        calibrate_floor(intr, np.zeros((5, 2)), np.c_[np.arange(5.0), np.zeros(5), np.zeros(5)])
    with pytest.raises(VisionError, match="only 0 views"):
        calibrate_charuco([np.full((720, 1280), 128, np.uint8)] * 3, SPEC)
    with pytest.raises(VisionError, match="smaller than the square"):
        BoardSpec(marker_m=0.05, square_m=0.04)


marker_rows = st.lists(st.tuples(st.integers(0, 49), st.floats(-2.0, 2.0), st.floats(-1.1, 1.1),
                                 st.sampled_from([0, 90, 180, -90, 33.5]), st.floats(0.05, 0.3)),
                       min_size=1, max_size=8, unique_by=lambda r: r[0])


@settings(max_examples=30, deadline=None)
@given(rows=marker_rows)
def test_points_file_round_trip(tmp_path_factory, rows):
    path = tmp_path_factory.mktemp("pts") / "points.toml"
    text = "".join(f"[[marker]]\nid = {i}\nx = {x!r}\ny = {y!r}\ntheta_deg = {t!r}\nsize_m = {s!r}\n"
                   for i, x, y, t, s in rows)
    path.write_text(text)
    got = load_floor_points(path)
    assert [m.marker_id for m in got.markers] == [r[0] for r in rows]
    for m, (_, x, y, t, s) in zip(got.markers, rows):
        c = m.corners()
        np.testing.assert_allclose(c.mean(axis=0), [x, y, 0.0], atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(c[1] - c[0]), s)
        edge = c[1] - c[0]
        assert np.isclose(np.arctan2(edge[1], edge[0]), np.radians(t), atol=1e-9) or \
            np.isclose(abs(np.radians(t)), np.pi)
