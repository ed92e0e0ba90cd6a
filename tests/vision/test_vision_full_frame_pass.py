"""A robot that only edge tracking can follow (one marker corner covered: detection cannot
find the square) stays tracked through the periodic full-frame passes and through a
frame where edge tracking itself misses it."""
import numpy as np

from mitotiani.vision import Frame

from vision_world import cover_marker_corner, make_localizer

FPS = 30.0
POSES = np.array([[-1.2, 0.6, 0.3], [1.1, 0.5, -1.0], [-0.9, -0.6, 2.0], [1.3, -0.7, -2.6]])
STEP = np.array([0.003, 0.0015, 0.0])      # per frame: ~0.1 m/s


def run_covered(loc, renderer, frames, covered_from=10, hidden=()):
    out = []
    for k in range(frames):
        truth = POSES + k * STEP
        img = renderer.render(truth, range(4))
        if k >= covered_from:
            cover_marker_corner(img, renderer, truth[0])
        if k in hidden:                      # the whole marker under a hand for a frame
            for c in range(4):
                cover_marker_corner(img, renderer, truth[0], corner=c, radius_px=14, grey=40)
        out.append((truth, loc.update(Frame(k / FPS, img))))
    return out


def test_covered_corner_defeats_detection(renderer, mapping, robot):
    # The premise: detection (the full-frame pass) cannot see the covered marker.
    loc = make_localizer(mapping, robot, range(4), use_roi=False, refine=False)
    res = run_covered(loc, renderer, 12)
    assert res[9][1].measured.all()
    assert not res[11][1].measured[0] and res[11][1].measured[1:].all()


def test_edge_tracked_robot_stays_tracked_through_full_frame_passes(renderer, mapping, robot):
    loc = make_localizer(mapping, robot, range(4), full_frame_every=7)
    res = run_covered(loc, renderer, 50)
    assert sum(r.full_frame for _, r in res[10:]) >= 5
    for truth, r in res:
        assert r.measured.all() and r.valid.all()
        assert np.hypot(*(r.poses[:, :2] - truth[:, :2]).T).max() < 0.001


def test_edge_tracking_picks_up_a_coasting_robot_again(renderer, mapping, robot):
    # One frame with the marker hidden: the robot coasts, and the next frame's edge
    # tracking starts from the coasted prediction (detection still cannot see it).
    loc = make_localizer(mapping, robot, range(4), full_frame_every=1000)
    res = run_covered(loc, renderer, 30, hidden={20})
    assert not res[20][1].measured[0] and res[20][1].valid[0]
    for truth, r in res[21:]:
        assert r.measured[0] and r.stats["refined"] == 4
        assert np.hypot(*(r.poses[0, :2] - truth[0, :2])) < 0.001
