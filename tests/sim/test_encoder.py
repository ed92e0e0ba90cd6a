"""Quadrature edges generated from shaft angles."""
import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from mitotiani_sim.plant import EDGE_DTYPE, GRAY, Plant, counts, edges_between

CPR = 12


def replay(edges, n_robots, robot_of_edge):
    """Apply edges to quadrature decoders starting at count 0; return (counts, ok)."""
    level = np.zeros((n_robots, 2), dtype=int)
    count = np.zeros((n_robots, 2), dtype=int)
    pos = {int(g): i for i, g in enumerate(GRAY)}
    for e, r in zip(edges, robot_of_edge):
        w = e["wheel"]
        changed = level[r, w] ^ e["ab"]
        assert changed in (1, 2), "every edge flips exactly one of A, B"
        step = (pos[int(e["ab"])] - pos[int(level[r, w])]) % 4
        count[r, w] += 1 if step == 1 else -1
        level[r, w] = e["ab"]
    return count


angle_paths = arrays(np.float64, st.tuples(st.integers(2, 12), st.just(4)),
                     elements=st.floats(-30, 30, allow_nan=False))


@settings(max_examples=60, deadline=None)
@given(steps=angle_paths, t0=st.integers(0, 10_000_000))
def test_edges_replay_to_the_final_count(steps, t0):
    angles = np.cumsum(steps, axis=0) * 0.1        # any path, reversals included
    angles[0] = 0.0
    edges, robot = edges_between(angles, t0, 100.0, CPR)
    assert edges.dtype == EDGE_DTYPE
    assert len(edges) == np.abs(np.diff(counts(angles, CPR), axis=0)).sum()
    final = counts(angles[-1], CPR).reshape(2, 2)
    np.testing.assert_array_equal(replay(edges, 2, robot), final)
    for r in range(2):
        t = edges["t_us"][robot == r].astype(np.int64)
        assert np.all(np.diff(t) >= 0)
        assert np.all((t >= t0) & (t <= t0 + 100 * (len(angles) - 1)))


def test_edge_count_equals_angle_times_cpr_and_times_are_uniform(robot):
    plant = Plant(robot, np.zeros((1, 3)))
    w = 1000.0                                 # rad/s at the motor shaft, held constant
    plant.x[:, 1] = w
    plant.model = plant.model.__class__(**{**plant.model.__dict__, "viscous": 0.0, "coulomb": 0.0,
                                           "k": 1e-12})
    edges, _ = plant.step(np.zeros((1, 2)), 0, 10_000)
    expected = w * 0.01 * robot.encoder.counts_per_motor_rev / (2 * np.pi)
    left = edges[edges["wheel"] == 0]
    assert len(left) == int(np.floor(expected))
    # Constant speed: edges one count period apart (to the µs rounding).
    period_us = 1e6 * 2 * np.pi / robot.encoder.counts_per_motor_rev / w
    np.testing.assert_allclose(np.diff(left["t_us"].astype(float)), period_us, atol=1.0)


def test_forward_rotation_counts_up_with_a_leading():
    angles = np.array([[0.0], [2 * np.pi / CPR * 4.5]])
    edges, _ = edges_between(angles, 0, 1000.0, CPR, wheels_per_robot=1)
    assert list(edges["ab"]) == [0b01, 0b11, 0b10, 0b00]


def test_a_period_with_more_edges_than_ever_gets_them_all(robot):
    """The plant keeps its edge buffers between periods and grows them when a period has
    more edges than they hold: the edges are still exactly those of its shaft path, and
    the buffers' address (the firmware's) moves with them."""
    plant = Plant(robot, np.zeros((2, 3)))
    full = np.array([[1.0, -1.0], [0.7, 1.0]])
    for j in range(30):                                  # up to speed, in 10 ms periods
        plant.step(full, j * 10_000, 10_000)
    before = plant.edges_address
    t0 = 300_000
    edges, robot_of = plant.step(full, t0, 400_000)     # 40x as long: far more edges
    angles, steps = plant._path[1][:, :, 2], plant._last[2]
    want, want_robot = edges_between(angles, t0, 400_000 / steps, robot.encoder.counts_per_motor_rev,
                                     phase=plant._phase)
    assert len(edges) > 64 * 2 * 4
    np.testing.assert_array_equal(edges, want)
    np.testing.assert_array_equal(robot_of, want_robot)
    assert plant.edges_address != before
    np.testing.assert_array_equal(plant.edge_rows, edges.view(np.uint32).reshape(-1, 2))
    assert plant.edge_starts.tolist() == [0, int((want_robot == 0).sum()), len(want)]
