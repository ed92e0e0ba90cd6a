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


def test_dim_blurred_noisy_frames_still_localize(camera, mapping, robot):
    """60 % exposure, 2 px motion blur, 1.5x the noise, JPEG 70: the 10 mm white margin
    blurs into the dark body, the harshest case here; most frames still measure."""
    from mitotiani_sim.camera import Effects, Renderer
    harsh = Effects(blur_sigma_px=0.8, motion_blur_px=2.0, motion_blur_angle_rad=0.4,
                    noise_sigma=3.0, exposure_gain=0.6, jpeg_quality=70)
    r = Renderer(camera, range(6), robot=robot, effects=harsh, seed=2)
    truth = spread_poses(np.random.default_rng(8), 6)
    loc = make_localizer(mapping, robot, range(6))
    measured, refined, pos, head = 0, 0, [], []
    for k in range(20):
        truth = truth + [0.004, 0.002, 0.01]
        res = loc.update(Frame(k / 30.0, r.render(truth, range(6))))
        assert res.valid.all()  # a missed frame coasts; nobody is lost
        measured += int(res.measured.sum())
        refined += res.stats["refined"]
        ok = res.measured
        pos += list(np.hypot(*(res.raw[ok, :2] - truth[ok, :2]).T))
        head += list(angle_error(res.raw[ok, 2], truth[ok, 2]))
    assert measured >= 0.9 * 20 * 6 and refined >= 0.75 * 20 * 6
    assert np.percentile(pos, 95) < 0.002 and np.degrees(np.mean(head)) < 0.5
