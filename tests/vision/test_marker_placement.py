"""The marker placement estimator on synthetic moves of a differential-drive robot with
unequal wheels: a glued-on marker is recovered from noisy poses, the conversion to the
axle centre inverts it, and data that cannot place the marker is refused."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.vision import VisionError
from mitotiani.vision.marker_placement import axle_poses, estimate_placement

BASE, RADIUS, FPS = 0.095, 0.0215, 30.0


def _arc(pose0: np.ndarray, v: float, omega: float, t: np.ndarray) -> np.ndarray:
    """Axle poses (len(t), 3) of a unicycle at constant (v, omega) from pose0."""
    x0, y0, th0 = pose0
    th = th0 + omega * t
    if abs(omega) < 1e-12:
        return np.column_stack([x0 + v * t * np.cos(th0), y0 + v * t * np.sin(th0), th])
    r = v / omega
    return np.column_stack([x0 + r * (np.sin(th) - np.sin(th0)), y0 - r * (np.cos(th) - np.cos(th0)), th])


def _wheels(w_l: float, w_r: float, r_l: float, r_r: float) -> tuple[float, float]:
    return (r_r * w_r + r_l * w_l) / 2, (r_r * w_r - r_l * w_l) / BASE


def _seen(axle: np.ndarray, placement, rng, sigma_m: float, sigma_rad: float) -> np.ndarray:
    """The marker poses the camera reports for these axle poses (+ noise)."""
    dx, dy, rot = placement
    c, s = np.cos(axle[:, 2]), np.sin(axle[:, 2])
    out = np.column_stack([axle[:, 0] + c * dx - s * dy, axle[:, 1] + s * dx + c * dy, axle[:, 2] + rot])
    out[:, :2] += rng.normal(0, sigma_m, (len(out), 2))
    out[:, 2] = np.angle(np.exp(1j * (out[:, 2] + rng.normal(0, sigma_rad, len(out)))))
    return out


def drive(placement, *, r_l=RADIUS, r_r=RADIUS, spin_w=5.0, spin_s=4.0, line_w=4.0, line_s=2.5,
          start=(0.3, -0.2, 0.4), seed=0, sigma_m=1e-4, sigma_rad=2e-3):
    """Marker poses of a spin in place (spin_w rad/s at the wheels, opposite) then a
    straight line (line_w at both wheels), as the firmware drives them."""
    rng = np.random.default_rng(seed)
    t_spin = np.arange(0, spin_s, 1 / FPS)
    spin = _arc(np.asarray(start, float), *_wheels(-spin_w, spin_w, r_l, r_r), t_spin)
    t_line = np.arange(0, line_s, 1 / FPS)
    line = _arc(spin[-1], *_wheels(line_w, line_w, r_l, r_r), t_line)
    return (_seen(spin, placement, rng, sigma_m, sigma_rad), _seen(line, placement, rng, sigma_m, sigma_rad))


def _angle(a: float) -> float:
    return abs(math.remainder(a, 2 * math.pi))


@settings(max_examples=60, deadline=None)
@given(dx=st.floats(-0.01, 0.01), dy=st.floats(-0.01, 0.01), rot=st.floats(-math.pi, math.pi),
       dr=st.floats(-0.0003, 0.0003), spin_w=st.sampled_from([-6.0, -4.0, 4.0, 6.0]),
       heading=st.floats(-math.pi, math.pi), seed=st.integers(0, 2 ** 16))
def test_placement_is_recovered_from_noisy_moves(dx, dy, rot, dr, spin_w, heading, seed):
    spin, line = drive((dx, dy, rot), r_l=RADIUS - dr / 2, r_r=RADIUS + dr / 2, spin_w=spin_w,
                       start=(0.1, 0.2, heading), seed=seed)
    est = estimate_placement(spin, line, wheel_base_m=BASE)
    # 0.1 mm / 2 mrad of noise per frame over ~100 frames: tenths of what the brief allows.
    assert math.hypot(est.dx_m - dx, est.dy_m - dy) < 2e-4
    assert _angle(est.rotation_rad - rot) < math.radians(0.1)
    assert est.spin_rms_m < 3e-4


def test_unequal_wheels_move_the_spin_off_the_axle_and_the_line_corrects_it():
    placement, dr = (0.002, -0.001, 0.03), 0.0003
    spin, line = drive(placement, r_l=RADIUS - dr / 2, r_r=RADIUS + dr / 2, sigma_m=0, sigma_rad=0)
    est = estimate_placement(spin, line, wheel_base_m=BASE)
    expected = BASE * dr / (2 * 2 * RADIUS)          # b (r_R - r_L) / (2 (r_R + r_L))
    assert est.spin_centre_m == pytest.approx(expected, rel=0.02)
    assert expected > 3e-4                           # so the correction mattered
    assert math.hypot(est.dx_m - placement[0], est.dy_m - placement[1]) < 2e-5


@settings(max_examples=40, deadline=None)
@given(poses=st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi)),
                      min_size=1, max_size=8),
       dx=st.floats(-0.05, 0.05), dy=st.floats(-0.05, 0.05), rot=st.floats(-math.pi, math.pi))
def test_axle_poses_invert_the_marker_placement(poses, dx, dy, rot):
    axle = np.array(poses)
    seen = _seen(axle, (dx, dy, rot), np.random.default_rng(0), 0.0, 0.0)
    back = axle_poses(seen, np.tile([dx, dy, rot], (len(axle), 1)))
    np.testing.assert_allclose(back[:, :2], axle[:, :2], atol=1e-9)
    assert np.all(np.abs(np.angle(np.exp(1j * (back[:, 2] - axle[:, 2])))) < 1e-9)
    assert np.all((back[:, 2] > -math.pi) & (back[:, 2] <= math.pi))


def test_unseen_frames_stay_unseen_and_are_skipped():
    assert np.isnan(axle_poses(np.full((2, 3), np.nan), np.zeros((2, 3)))).all()
    spin, line = drive((0.003, 0.001, 0.02))
    spin[::3] = np.nan
    line[5:9] = np.nan
    est = estimate_placement(spin, line, wheel_base_m=BASE)
    assert math.hypot(est.dx_m - 0.003, est.dy_m - 0.001) < 2e-4
    assert est.frames == (int(np.isfinite(spin[:, 0]).sum()), int(np.isfinite(line[:, 0]).sum()))


@pytest.mark.parametrize("moves, match", [
    (dict(spin_s=2.0), "turned .* deg, at least 360"),
    (dict(line_s=0.5), "moved .* mm, at least 100"),
    (dict(line_w=0.0), "moved 0 mm"),
    (dict(spin_w=0.0), r"marker turned \d deg, at least 360"),
    (dict(r_l=0.018), "turned .* deg while driving straight"),
])
def test_moves_that_cannot_place_the_marker_are_refused(moves, match):
    spin, line = drive((0.002, 0.0, 0.0), **moves)
    with pytest.raises(VisionError, match=match):
        estimate_placement(spin, line, wheel_base_m=BASE)


def test_too_few_frames_and_a_spin_not_in_place_are_refused():
    spin, line = drive((0.002, 0.0, 0.0))
    with pytest.raises(VisionError, match="spin: 10 frames"):
        estimate_placement(spin[:10], line, wheel_base_m=BASE)
    with pytest.raises(VisionError, match="line: 0 frames"):
        estimate_placement(spin, np.full_like(line, np.nan), wheel_base_m=BASE)
    pushed = spin.copy()
    pushed[:, 0] += np.linspace(0, 0.02, len(spin))      # pushed 2 cm while spinning
    with pytest.raises(VisionError, match="did not turn in place"):
        estimate_placement(pushed, line, wheel_base_m=BASE)
    with pytest.raises(VisionError, match=r"expected \(frames, 3\)"):
        estimate_placement(spin[:, :2], line, wheel_base_m=BASE)
