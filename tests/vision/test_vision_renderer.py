"""The simulator's camera renderer against its own projection (the ground truth)."""
import cv2
import numpy as np
import pytest

from mitotiani_sim.camera import CameraConfigError, CameraModel, Effects, Occluder, Renderer

CLEAN = Effects(blur_sigma_px=0.0, noise_sigma=0.0, vignetting=0.0, jpeg_quality=None)


def subpix_detect(img):
    p = cv2.aruco.DetectorParameters()
    p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    p.minMarkerDistanceRate = 0.05
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), p)
    corners, ids, _ = det.detectMarkers(img)
    return np.asarray(corners).reshape(-1, 4, 2), np.asarray(ids).reshape(-1)


def test_markers_appear_where_the_lens_model_projects_them(camera, robot):
    r = Renderer(camera, range(6), robot=robot, effects=CLEAN)
    # Centre and the corners of the view, where the distortion is strongest.
    poses = np.array([[0.0, 0.0, 0.3], [-1.9, 1.0, 1.0], [1.9, 1.0, -2.0], [-1.9, -1.0, 2.9],
                      [1.9, -1.0, -0.5], [1.0, 0.3, 1.7]])
    corners, ids = subpix_detect(r.render(poses, range(6)))
    assert sorted(ids) == list(range(6))
    truth = camera.project(r.marker_corners_world(poses[ids]).reshape(-1, 3)).reshape(-1, 4, 2)
    # SUBPIX pulls corners ~0.3 px towards the marker centre (a detector bias, see the
    # coverage test below for the renderer's own exactness), so compare marker centres.
    centre_err = np.hypot(*(corners.mean(axis=1) - truth.mean(axis=1)).T)
    assert centre_err.mean() < 0.1 and centre_err.max() < 0.25
    assert np.hypot(*(corners - truth).reshape(-1, 2).T).max() < 1.0
    # Without the distortion term the corners would be pixels away near the image corners.
    flat = cv2.projectPoints(r.marker_corners_world(poses[ids]).reshape(-1, 3), camera.rvec, camera.t,
                             camera.K, None)[0].reshape(-1, 4, 2)
    assert np.hypot(*(flat - truth).reshape(-1, 2).T).max() > 5


@pytest.mark.parametrize("x0, y0", [(-0.15, 0.15), (1.2, 0.8), (-2.0, -0.6)])
def test_rendered_coverage_is_the_projected_area(camera, robot, x0, y0):
    """A black 0.3 m square on the floor: per-pixel coverage (white render minus black
    render) must sum to the area of its distorted outline, centred on its centroid."""
    r = Renderer(camera, [], robot=robot, effects=CLEAN)
    R = np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]])
    black = np.zeros((300, 300), np.uint8)
    t = np.array([x0, y0, 0.0])
    cov = (r.render_plane(black + 255, 0.001, R, t).astype(float)
           - r.render_plane(black, 0.001, R, t).astype(float)) / 255.0
    s = np.linspace(0.0, 0.3, 400)
    edge = np.concatenate([np.c_[x0 + s, y0 + 0 * s], np.c_[x0 + 0.3 + 0 * s, y0 - s],
                           np.c_[x0 + 0.3 - s, y0 - 0.3 + 0 * s], np.c_[x0 + 0 * s, y0 - 0.3 + s]])
    outline = camera.project(np.c_[edge, np.zeros(len(edge))]).astype(np.float32)
    m = cv2.moments(outline)
    rows, cols = np.indices(cov.shape)
    assert cov.sum() == pytest.approx(m["m00"], rel=1e-3)
    assert (cov * cols).sum() / cov.sum() == pytest.approx(m["m10"] / m["m00"], abs=0.02)
    assert (cov * rows).sum() / cov.sum() == pytest.approx(m["m01"] / m["m00"], abs=0.02)


def test_only_the_robots_neighbourhood_changes(camera, robot):
    r = Renderer(camera, [4], robot=robot, seed=1)
    empty = r.render(np.zeros((0, 3)), [])
    one = r.render(np.array([[0.5, 0.2, 0.0]]), [4])
    changed = np.argwhere(empty != one)
    centre = camera.project(np.array([[0.5, 0.2, robot.geometry.height_m]]))[0]
    assert len(changed) > 0
    assert np.abs(changed[:, ::-1] - centre).max() < 60  # px: body + blur + JPEG block


def test_same_seed_same_frames_other_seed_other_noise(camera, robot):
    poses = np.array([[0.1, 0.1, 0.1], [-0.5, 0.4, 2.0]])
    a = Renderer(camera, [1, 2], robot=robot, seed=5).render(poses, [1, 2])
    b = Renderer(camera, [1, 2], robot=robot, seed=5).render(poses, [1, 2])
    c = Renderer(camera, [1, 2], robot=robot, seed=6).render(poses, [1, 2])
    assert a.shape == (camera.height, camera.width) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    assert (a != c).mean() > 0.1


def test_regions_degraded_together_are_those_degraded_one_by_one():
    """Stacking regions for the noise and one JPEG round trip changes no pixel, also for
    regions that end inside a JPEG block."""
    rng = np.random.default_rng(3)
    shapes = [(64, 64), (50, 37), (9, 13), (56, 72)]
    regions = [rng.uniform(0, 255, s).astype(np.float32) for s in shapes]
    gains = [rng.uniform(0.7, 1.0, s).astype(np.float32) for s in shapes]
    for effects in (Effects(), Effects(motion_blur_px=2.0, jpeg_quality=60)):
        seq = np.random.default_rng(9)   # one generator: region after region
        one_by_one = [effects.apply(r, g, seq) for r, g in zip(regions, gains)]
        together = effects.apply_many(regions, gains, np.random.default_rng(9))
        for a, b in zip(one_by_one, together):
            np.testing.assert_array_equal(a, b)


def test_occluder_hides_the_marker(camera, robot):
    r = Renderer(camera, [0, 1], robot=robot)
    poses = np.array([[-0.6, 0.0, 0.0], [0.6, 0.0, 0.0]])
    cover = Occluder.world_rect(-0.75, -0.15, -0.45, 0.15, z=0.5)
    _, ids = subpix_detect(r.render(poses, [0, 1], occluders=[cover]))
    assert ids.tolist() == [1]
    x0, y0 = camera.project(np.array([[0.6, 0.0, 0.1]]))[0].astype(int) - 30
    _, ids = subpix_detect(r.render(poses, [0, 1], occluders=[Occluder(image_rect=(x0, y0, x0 + 60, y0 + 60))]))
    assert ids.tolist() == [0]


def test_bad_inputs_are_refused(camera, robot):
    r = Renderer(camera, [0, 1], robot=robot)
    with pytest.raises(ValueError, match="not given to the Renderer"):
        r.render(np.zeros((1, 3)), [7])
    with pytest.raises(ValueError, match="2 poses but 1 marker ids"):
        r.render(np.zeros((2, 3)), [0])
    with pytest.raises(ValueError, match="distinct"):
        Renderer(camera, [3, 3], robot=robot)
    with pytest.raises(ValueError, match="not in the dictionary"):
        Renderer(camera, [50], robot=robot)
    with pytest.raises(CameraConfigError, match="unknown key"):
        CameraModel.from_config({"focal": 700})
    with pytest.raises(CameraConfigError, match="5 values"):
        CameraModel.from_config({"dist": [0.1, 0.0]})
    with pytest.raises(ValueError, match="jpeg_quality"):
        Effects(jpeg_quality=0)
