"""Pose accuracy on rendered 1280x720 frames: distortion, blur, noise and JPEG on."""
import numpy as np

from mitotiani.vision import Frame, MarkerDetector, marker_poses

from vision_world import angle_error, make_localizer, spread_poses


def test_marker_poses_meet_the_accuracy_targets(renderer, mapping, robot):
    rng = np.random.default_rng(11)
    detector = MarkerDetector()
    pos_err, head_err, missed = [], [], 0
    for _ in range(12):
        truth = spread_poses(rng, 16)
        corners, ids = detector.detect(renderer.render(truth, range(16)))
        est = marker_poses(corners, mapping, robot.geometry.height_m)
        missed += 16 - len(ids)
        pos_err += list(np.hypot(*(est[:, :2] - truth[ids, :2]).T))
        head_err += list(angle_error(est[:, 2], truth[ids, 2]))
    pos_mm = np.array(pos_err) * 1e3
    assert missed == 0
    assert pos_mm.mean() <= 1.0
    assert np.percentile(pos_mm, 95) <= 2.0
    assert np.degrees(np.mean(head_err)) <= 0.5


def test_plane_mapping_has_no_parallax_where_a_floor_homography_would(renderer, mapping, robot):
    """Markers 10 cm up near the image corners: mapped to z = 0 they would be cm off."""
    truth = np.array([[-1.95, 1.05, 0.4], [1.95, -1.05, -2.0], [1.95, 1.05, 2.5]])
    corners, ids = MarkerDetector().detect(renderer.render(truth, range(3)))
    assert sorted(ids) == [0, 1, 2]
    at_height = marker_poses(corners, mapping, robot.geometry.height_m)
    on_floor = marker_poses(corners, mapping, 0.0)
    assert np.hypot(*(at_height[:, :2] - truth[ids, :2]).T).max() < 0.002
    assert np.hypot(*(on_floor[:, :2] - truth[ids, :2]).T).min() > 0.05


def test_filtered_poses_follow_moving_robots(renderer, mapping, robot):
    n, fps = 4, 30.0
    base = np.array([[-1.0, 0.5], [1.0, 0.5], [-1.0, -0.5], [1.0, -0.5]])
    loc = make_localizer(mapping, robot, range(n))
    errs = []
    for k in range(45):
        t = k / fps
        a = 0.8 * t + np.arange(n)
        truth = np.c_[base + 0.2 * np.c_[np.cos(a), np.sin(a)], np.angle(np.exp(1j * (a + np.pi / 2)))]
        res = loc.update(Frame(t, renderer.render(truth, range(n))))
        assert res.valid.all() and res.measured.all()
        if k >= 10:
            errs.append(np.hypot(*(res.poses[:, :2] - truth[:, :2]).T))
    assert np.mean(errs) < 0.002
