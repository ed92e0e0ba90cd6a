"""The fast camera's compiled loops (camera/fast.py) give the numpy path they replaced
bit for bit: marker offsets, plate parallax, pose noise and heading wrap."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from mitotiani.vision.marker_placement import marker_poses_from_axles
from mitotiani_sim.camera import CameraModel, fast

EDGES = [math.pi, -math.pi, math.nextafter(math.pi, 4.0), 3 * math.pi, 0.0, -0.0, 1e-300]
angle = st.one_of(st.floats(-1e3, 1e3), st.sampled_from(EDGES))
coord = st.floats(-10.0, 10.0)


def poses_of(n):
    return st.lists(st.tuples(coord, coord, angle), min_size=n, max_size=n).map(
        lambda rows: np.array(rows, float).reshape(n, 3))


@st.composite
def scenes(draw):
    n = draw(st.integers(1, 12))
    poses = draw(poses_of(n))
    offsets = None if draw(st.booleans()) else draw(arrays(
        float, (n, 3), elements=st.floats(-0.05, 0.05)))
    heights = None if draw(st.booleans()) else draw(arrays(
        float, n, elements=st.floats(0.0, 0.2)))
    return poses, offsets, heights


def numpy_trig_is_libm(x: np.ndarray) -> bool:
    """Whether numpy's float64 cos, sin and atan2 of x are the C library's (math's), as
    they are on this machine; numpy may use its own SIMD routines on others (AVX-512)."""
    x = x[np.isfinite(x)]
    return all(np.array_equal(f(x), np.array([g(v) for v in x])) for f, g in
               ((np.cos, math.cos), (np.sin, math.sin))) and np.array_equal(
        np.arctan2(x, 1.0 - x), np.array([math.atan2(v, 1.0 - v) for v in x]))


def assert_same(got: np.ndarray, want: np.ndarray, angles: np.ndarray) -> None:
    """Bit for bit where numpy's trigonometry is the C library's, which the compiled loops
    call; within 2 units in the last place otherwise (same NaNs either way)."""
    if numpy_trig_is_libm(angles):
        assert got.tobytes() == want.tobytes()
    else:
        assert np.array_equal(np.isnan(got), np.isnan(want))
        ok = ~np.isnan(want)
        np.testing.assert_array_max_ulp(got[ok], want[ok], maxulp=2)


def numpy_seen(poses, offsets, projector):
    seen = poses.copy() if offsets is None else marker_poses_from_axles(poses, offsets)
    if projector is not None:
        seen[:, :2] = projector(seen[:, :2])
    return seen


@settings(max_examples=300, deadline=None)
@given(scenes())
def test_seen_is_the_numpy_marker_and_parallax_path(scene):
    poses, offsets, heights = scene
    projector = None if heights is None else CameraModel.from_config({}).plane_projector(heights, 0.1)
    got = np.empty_like(poses)
    fast.seen(poses, fast.NO_OFFSETS if offsets is None else offsets,
              fast.NO_CENTRE if projector is None else projector.centre,
              fast.NO_FACTOR if projector is None else projector.factor, got)
    assert_same(got, numpy_seen(poses, offsets, projector), poses[:, 2])


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 12).flatmap(lambda n: st.tuples(
    poses_of(n), arrays(float, (n, 3), elements=st.floats(-6, 6)),
    arrays(bool, n), st.floats(0.0, 0.1))))
def test_noisy_is_the_numpy_noise_and_wrap(case):
    truth, draws, hidden, sigma_m = case
    sigma = np.array([sigma_m, sigma_m, sigma_m / 0.08])
    want = truth + draws * sigma
    z = np.exp(1j * want[:, 2])
    want[:, 2] = np.arctan2(z.imag, z.real)
    want[hidden] = np.nan
    got = np.empty_like(truth)
    fast.noisy(truth, draws, sigma, hidden, got)
    assert_same(got, want, truth[:, 2] + draws[:, 2] * sigma[2])
    assert np.all(np.isnan(got[hidden])) and np.all(np.abs(got[~hidden, 2]) <= math.pi)


def test_the_projector_moves_points_as_seen_on_plane_says():
    cam = CameraModel.from_config({})
    z = np.array([0.05, 0.12])
    xy = np.array([[1.0, -0.5], [-1.5, 0.7]])
    proj = cam.plane_projector(z, 0.1)
    assert np.array_equal(proj(xy), cam.seen_on_plane(xy, z, 0.1))
    assert np.allclose(proj(xy)[0], xy[0], atol=0.1) and not np.allclose(proj(xy), xy)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(
    arrays(float, (n, 2), elements=st.floats(-1, 1)), st.lists(st.integers(0, 10_000), min_size=1, max_size=5),
    st.booleans())))
def test_seen_between_is_seen_of_the_plants_pose(case):
    """The capture in one call (seen_between at plant.substep_at) is seen(plant.pose_at)."""
    from mitotiani.robot import load_robot
    from mitotiani_sim.plant import Plant
    duty, times, with_offsets = case
    n = len(duty)
    plant = Plant(load_robot(), np.column_stack([np.arange(n) * 0.3, np.zeros(n), np.linspace(-3, 3, n)]))
    offsets = np.full((n, 3), 0.01) * np.arange(1, n + 1)[:, None] if with_offsets else fast.NO_OFFSETS
    proj = CameraModel.from_config({}).plane_projector(np.full(n, 0.11), 0.1)
    for step in range(3):
        plant.period(duty, 10_000 * step, 10_000)
        for t in [10_000 * step + tt for tt in times]:
            want = np.empty((n, 3))
            fast.seen(plant.pose_at(t), offsets, proj.centre, proj.factor, want)
            got = np.empty((n, 3))
            at = plant.substep_at(t)
            if at is None:
                assert t >= 10_000 * (step + 1)
                fast.seen(plant.pose, offsets, proj.centre, proj.factor, got)
            else:
                fast.seen_between(plant.path, at[0], at[1], offsets, proj.centre, proj.factor, got)
            assert got.tobytes() == want.tobytes()
