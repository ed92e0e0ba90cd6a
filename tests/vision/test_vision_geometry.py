"""Pixel <-> plane mapping: an exact inverse of the projection for any camera and height."""
import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani.vision import CameraPose, Intrinsics, PlaneMapping
from mitotiani_sim.camera import CameraModel

cameras = st.fixed_dictionaries({
    # Lenses whose distortion polynomial stays invertible over the image.
    "fx": st.floats(700, 1100), "position_m": st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3),
                                                        st.floats(1.8, 3.2)),
    "roll_rad": st.floats(-0.08, 0.08), "pitch_rad": st.floats(-0.08, 0.08),
    "yaw_rad": st.floats(-3.1, 3.1),
    "dist": st.tuples(st.floats(-0.12, 0.05), st.floats(0.0, 0.05), st.floats(-0.002, 0.002),
                      st.floats(-0.002, 0.002), st.just(0.0)),
})


@settings(max_examples=60, deadline=None)
@given(cfg=cameras, z=st.floats(0.0, 0.3), seed=st.integers(0, 2**32 - 1))
def test_to_plane_inverts_the_projection(cfg, z, seed):
    cam = CameraModel.from_config({**cfg, "fy": cfg["fx"]})
    mapping = PlaneMapping(Intrinsics(cam.K, cam.dist, cam.width, cam.height),
                           CameraPose(cam.rvec, cam.t))
    rng = np.random.default_rng(seed)
    # Points that the camera sees well inside its field of view.
    px = rng.uniform([100, 60], [cam.width - 100, cam.height - 60], size=(50, 2))
    xy = mapping.to_plane(px, z)
    back = mapping.project(np.c_[xy, np.full(len(xy), z)])
    np.testing.assert_allclose(back, px, atol=1e-6)


def test_fast_undistortion_matches_the_iterative_one(mapping):
    rng = np.random.default_rng(0)
    px = rng.uniform([0, 0], [1279, 719], size=(500, 2))
    import cv2
    exact = cv2.undistortPoints(px.reshape(-1, 1, 2), mapping.intrinsics.K, mapping.intrinsics.dist,
                                P=mapping.intrinsics.K,
                                criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-10))
    err = mapping.undistort_fast(px) - exact.reshape(-1, 2)
    # remap's 1/32 px position steps: small, and unbiased over many points.
    assert np.abs(err).max() < 0.03 and np.abs(err.mean(axis=0)).max() < 3e-3
