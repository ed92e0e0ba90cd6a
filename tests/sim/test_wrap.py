"""The plant's headings are in (-pi, pi], as the host's: one angle wrap for both (the
compiled loops' scalar wrap agrees with mitotiani.vision.track.wrap bit for bit)."""
import math

import numpy as np
from hypothesis import given, strategies as st

from mitotiani.vision.track import wrap
from mitotiani_sim.plant import Plant, kernel

JUST_ABOVE_PI = math.nextafter(math.pi, 4.0)     # pi - it rounds mod(., 2 pi) to 2 pi


@given(st.one_of(st.floats(-1e6, 1e6), st.sampled_from(
    [math.pi, -math.pi, JUST_ABOVE_PI, -JUST_ABOVE_PI, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 1e-300])))
def test_the_compiled_wrap_is_the_hosts(a):
    got = kernel.wrap_angle(a)
    assert np.float64(got).tobytes() == wrap(np.array([a]))[0].tobytes()
    assert -math.pi < got <= math.pi


def test_a_heading_just_past_pi_is_pi_not_minus_pi(robot):
    plant = Plant(robot, [[0.0, 0.0, JUST_ABOVE_PI], [0.0, 1.0, -JUST_ABOVE_PI]])
    plant.step(np.zeros((2, 2)), 0, 10_000)              # standing still: only the wrap acts
    assert plant.pose[0, 2] == math.pi
    assert -math.pi < plant.pose[1, 2] <= math.pi
    assert np.all(plant.pose_at(5_000)[:, 2] > -math.pi)
    assert np.all(plant.path[:, :, 2] == plant.path[0, :, 2])
