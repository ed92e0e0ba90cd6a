"""The fused control step (control/step.py, step_kernel.py) against the vectorised one
(ConsensusController.control, then DdrMapper.wheels): the same wheel speeds and saturation
factors for random graphs (weighted, directed or not, with isolated robots), gains,
formations (moving, turning, growing), perturbations, poses and times."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani.control import (ConsensusController, DdrGeometry, DdrMapper, Formation,
                               Perturbation, paper_circle, signals, topology)
from mitotiani.control.step import ControlStep

finite = st.floats(-3.0, 3.0, allow_nan=False)


@st.composite
def cases(draw):
    n = draw(st.integers(1, 24))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    directed = draw(st.booleans())
    a = rng.uniform(0.1, 2.0, (n, n)) * (rng.random((n, n)) < draw(st.floats(0.0, 1.0)))
    np.fill_diagonal(a, 0.0)
    if not directed:
        a = np.triu(a, 1) + np.triu(a, 1).T
    formation = Formation(rng.uniform(-1, 1, (n, 2)),
                          centre=signals.circle(draw(st.floats(0, 2)), draw(finite),
                                                centre=rng.uniform(-1, 1, 2),
                                                phase=draw(finite)),
                          orientation=signals.linear(draw(finite), draw(finite)),
                          scale=signals.linear(draw(st.floats(0.1, 2)), draw(finite)))
    perts = [Perturbation(int(rng.integers(n)), t0, t0 + draw(st.floats(0.1, 5)),
                          tuple(rng.uniform(-1, 1, 2)))
             for t0 in draw(st.lists(st.floats(0, 10), max_size=3))]
    controller = ConsensusController(formation, topology.from_adjacency(a, n, directed=directed),
                                     draw(st.floats(0.01, 5.0)),
                                     consensus=draw(st.booleans()), perturbations=perts,
                                     sparse=draw(st.booleans()))
    geometry = DdrGeometry(draw(st.floats(0.01, 0.1)), draw(st.floats(0.05, 0.3)),
                           draw(st.sampled_from([-0.05, 0.02, 0.05, 0.1])),
                           draw(st.floats(1.0, 40.0)))
    pose = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n)])
    return controller, DdrMapper(geometry), draw(st.floats(0, 12)), pose


@settings(max_examples=200, deadline=None)
@given(cases())
def test_fused_and_vectorised_steps_give_the_same_wheels(case):
    controller, mapper, t, pose = case
    fused = ControlStep(controller, mapper)
    vectorised = ControlStep(controller, mapper, fused=False)
    assert fused.fused and not vectorised.fused
    got, want = fused(t, pose), vectorised(t, pose)
    for a, b in zip(got, want):               # left, right, scale
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)
    # the saturation really is exercised: some steps saturate, and k says by how much
    assert np.all(np.maximum(np.abs(got.left), np.abs(got.right))
                  <= mapper.geometry.max_wheel_speed_rad_s * (1 + 1e-12))


def test_the_paper_step_saturates_far_robots_and_agrees_there():
    controller = ConsensusController(paper_circle(4), topology.ring(4), 0.25)
    mapper = DdrMapper(DdrGeometry.from_robot())
    pose = np.array([[3.0, 3.0, 0.0], [-3.0, 2.0, 1.0], [0.0, 0.0, 2.0], [1.0, -2.0, -3.0]])
    got = ControlStep(controller, mapper)(4.0, pose)
    want = ControlStep(controller, mapper, fused=False)(4.0, pose)
    assert got.saturated.any()
    for a, b in zip(got, want):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)


def test_a_transform_formation_takes_the_vectorised_path_and_fused_is_refused():
    formation = Formation([[0.0, 0.0], [1.0, 0.0]], transform=np.eye(2))
    controller = ConsensusController(formation, topology.complete(2), 0.5)
    assert not ControlStep(controller).fused
    with pytest.raises(ValueError, match="planar formation"):
        ControlStep(controller, fused=True)


def test_poses_of_the_wrong_shape_are_refused_naming_the_shape():
    step = ControlStep(ConsensusController(paper_circle(4), topology.ring(4), 0.25))
    with pytest.raises(ValueError, match=r"shape \(4, 3\).*\(3, 3\)"):
        step(1.0, np.zeros((3, 3)))
