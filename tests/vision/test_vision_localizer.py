"""Localizer behaviour: occlusion, image borders, lost and found, ROI vs full frame."""
import numpy as np
import pytest

from mitotiani.vision import Frame, VisionError
from mitotiani_sim.camera import Occluder

from vision_world import angle_error, make_localizer, spread_poses

FPS = 30.0
POSES = np.array([[-1.2, 0.6, 0.3], [1.1, 0.5, -1.0], [-0.9, -0.6, 2.0], [1.3, -0.7, -2.6]])


def run(loc, renderer, frames, poses=POSES, occluders_at=lambda k: ()):
    out = []
    for k in range(frames):
        img = renderer.render(poses, range(len(poses)), occluders=occluders_at(k))
        out.append(loc.update(Frame(loc.frames / FPS, img)))
    return out


def test_occluded_robot_coasts_then_is_lost_and_others_are_unaffected(renderer, mapping, robot):
    loc = make_localizer(mapping, robot, range(4))
    coast = loc.settings.tracker.max_coast_frames
    x, y = POSES[2, :2]
    box = Occluder.world_rect(x - 0.1, y - 0.1, x + 0.1, y + 0.1, z=0.4)
    start = 10
    res = run(loc, renderer, start + coast + 6, occluders_at=lambda k: [box] if k >= start else [])
    for k, r in enumerate(res):
        assert r.valid[[0, 1, 3]].all() and r.measured[[0, 1, 3]].all()
        hidden = k - start + 1  # frames robot 2 has been hidden, counting this one
        assert r.measured[2] == (hidden <= 0)
        assert r.valid[2] == (hidden <= coast)
        assert r.lost[2] == (hidden > coast)
    # While coasting, a still robot's estimate stays put.
    assert np.hypot(*(res[start + coast - 1].poses[2, :2] - POSES[2, :2])) < 0.005


def test_lost_robot_is_found_again_by_the_full_frame_pass(renderer, mapping, robot):
    loc = make_localizer(mapping, robot, range(4), full_frame_every=1000, lost_search_every=3)
    gone = POSES.copy()
    gone[1, :2] = [5.0, 5.0]  # out of view
    run(loc, renderer, 3)
    res = run(loc, renderer, 12, poses=gone)
    assert res[-1].lost[1] and not res[-1].lost[[0, 2, 3]].any()
    moved = POSES.copy()
    moved[1] = [0.2, -0.9, 1.0]  # reappears somewhere else
    res = run(loc, renderer, 4, poses=moved)
    assert any(r.full_frame for r in res)
    assert not res[-1].lost.any()
    assert np.hypot(*(res[-1].poses[1, :2] - moved[1, :2])) < 0.002


@pytest.mark.parametrize("refine", [False, True])
def test_region_of_interest_poses_equal_full_frame_poses(renderer, mapping, robot, refine):
    rng = np.random.default_rng(5)
    poses = spread_poses(rng, 12)
    roi = make_localizer(mapping, robot, range(12), full_frame_every=1000, refine=refine)
    full = make_localizer(mapping, robot, range(12), use_roi=False)
    for k in range(8):
        poses = poses + [0.01, -0.005, 0.02]
        frame = Frame(k / FPS, renderer.render(poses, range(12)))
        a, b = roi.update(frame), full.update(frame)
        assert a.full_frame == (k == 0) and b.full_frame
        if not refine:
            # Detection in the ROI mosaic sees the same pixels around each marker: sub-
            # micrometre, headings within 0.06 deg (the contour fit may pick a different
            # threshold window's contour).
            np.testing.assert_allclose(a.raw[:, :2], b.raw[:, :2], atol=1e-5)
            np.testing.assert_allclose(a.raw[:, 2], b.raw[:, 2], atol=1e-3)
        else:
            # Edge refinement is another estimator: equal within the accuracy budget
            # (single-frame headings of the ~20 px markers at the image edge scatter ~1 deg
            # in either estimator).
            assert np.hypot(*(a.raw[:, :2] - b.raw[:, :2]).T).max() < 1e-3
            heading_diff = np.degrees(angle_error(a.raw[:, 2], b.raw[:, 2]))
            assert heading_diff.mean() < 0.4 and heading_diff.max() < 2.0
            if k >= 2:  # (at k = 1 the velocity is unknown: a 3.5 px jump, detected instead)
                assert a.stats["refined"] == 12
    assert roi.totals["full_frame_passes"] == 1


def test_markers_near_the_image_border_are_found(renderer, mapping, robot, camera):
    # Marker centres 20 px from the image border (corners ~5 px from it), robot bodies
    # partly out of view: where the white margin meets the frame edge.
    px = np.array([[20, 360], [camera.width - 21, 300], [640, 20], [800, camera.height - 21],
                   [24, camera.height - 24]], float)
    xy = mapping.to_plane(px, robot.geometry.height_m)
    edge = np.c_[xy, [0.0, 1.5, -1.0, 3.0, 0.7]]
    corners = camera.project(renderer.marker_corners_world(edge).reshape(-1, 3))
    assert corners.min() > 0 and (corners.max(axis=0) < [camera.width, camera.height]).all()
    loc = make_localizer(mapping, robot, range(5))
    res = run(loc, renderer, 3, poses=edge)
    assert res[-1].measured.all()
    assert np.hypot(*(res[-1].raw[:, :2] - edge[:, :2]).T).max() < 0.003


def test_unknown_marker_ids_are_ignored_and_counted(renderer, mapping, robot):
    loc = make_localizer(mapping, robot, [0, 1])  # markers 2 and 3 belong to nobody
    res = run(loc, renderer, 1)
    assert res[0].measured.all() and res[0].stats["unknown_ids"] == 2
    assert loc.totals["unknown_ids"] == 2


def test_outlier_far_from_prediction_is_rejected(renderer, mapping, robot):
    loc = make_localizer(mapping, robot, range(4), full_frame_every=1)
    run(loc, renderer, 5)
    jumped = POSES.copy()
    jumped[0, :2] += [0.5, 0.0]  # a 0.5 m jump in 1/30 s: a wrong detection, not motion
    res = run(loc, renderer, 1, poses=jumped)
    assert res[0].stats["rejected"] == 1 and not res[0].measured[0] and res[0].valid[0]
    assert np.hypot(*(res[0].poses[0, :2] - POSES[0, :2])) < 0.01


@pytest.mark.parametrize("ids, message", [([3, 5, 3], "used by more than one robot"),
                                          ([0, 50], "not in the dictionary"),
                                          ([], "one marker id per robot")])
def test_bad_marker_ids_are_refused(mapping, robot, ids, message):
    with pytest.raises(VisionError, match=message):
        make_localizer(mapping, robot, ids)


def test_edge_refinement_refuses_a_different_marker_in_place(renderer, mapping, robot):
    loc = make_localizer(mapping, robot, range(4))
    run(loc, renderer, 4)
    assert loc.update(Frame(loc.frames / FPS, renderer.render(POSES, range(4)))).stats["refined"] == 4
    # Same place, same outline, other cells: marker 7 belongs to nobody.
    img = renderer.render(POSES, [7, 1, 2, 3])
    res = loc.update(Frame(loc.frames / FPS, img))
    assert res.stats["refined"] == 3 and not res.measured[0] and res.measured[1:].all()
    assert res.stats["unknown_ids"] == 1  # found by the fallback detection in its region


def test_lost_robot_is_found_at_once_where_it_vanished(renderer, mapping, robot):
    # No full-frame passes at all: only the search region around the last position.
    loc = make_localizer(mapping, robot, range(4), full_frame_every=10**6, lost_search_every=10**6)
    x, y = POSES[2, :2]
    box = Occluder.world_rect(x - 0.1, y - 0.1, x + 0.1, y + 0.1, z=0.4)
    coast = loc.settings.tracker.max_coast_frames
    res = run(loc, renderer, 5 + coast + 10, occluders_at=lambda k: [box] if k >= 5 else [])
    assert res[-1].lost[2]
    back = run(loc, renderer, 1)[0]
    assert back.measured.all() and not back.full_frame
    assert np.hypot(*(back.poses[2, :2] - POSES[2, :2])) < 0.002


def test_frame_of_another_resolution_is_refused(mapping, robot):
    loc = make_localizer(mapping, robot, range(2))
    with pytest.raises(VisionError, match="calibrated at 1280x720"):
        loc.update(Frame(0.0, np.zeros((480, 640), np.uint8)))
