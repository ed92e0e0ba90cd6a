"""The compiled control step (control/step.py, step_kernel.py), the run loop's, against the
vectorised formulas it implements (ddr.control_point, consensus_control, the DDR mapping
with saturate_wheels): the same ξ, u, wheel speeds and saturation factors for random graphs
(weighted, directed or not, isolated robots, no consensus term), membership weights, gains,
poses and per-robot geometries; and the whole step at t against ConsensusController.control
then DdrMapper.wheels for moving, turning, growing formations with perturbations."""
from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani.control import (ConsensusController, DdrGeometry, DdrMapper, Formation,
                               Perturbation, consensus_control, ddr, paper_circle, signals,
                               topology)
from mitotiani.control.step import ControlStep

finite = st.floats(-3.0, 3.0, allow_nan=False)
TOL = dict(rtol=1e-9, atol=1e-9)


def _topology(draw, rng, n):
    directed = draw(st.booleans())
    a = rng.uniform(0.1, 2.0, (n, n)) * (rng.random((n, n)) < draw(st.floats(0.0, 1.0)))
    np.fill_diagonal(a, 0.0)
    if not directed:
        a = np.triu(a, 1) + np.triu(a, 1).T
    return topology.from_adjacency(a, n, directed=directed)


def _geometry(draw):
    return DdrGeometry(draw(st.floats(0.01, 0.1)), draw(st.floats(0.05, 0.3)),
                       draw(st.sampled_from([-0.05, 0.02, 0.05, 0.1])),
                       draw(st.floats(1.0, 40.0)))


@st.composite
def frames(draw):
    """A controller, per-robot geometries and one frame's inputs, as the run loop has them."""
    n = draw(st.integers(1, 24))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    controller = ConsensusController(paper_circle(n), _topology(draw, rng, n),
                                     draw(st.floats(0.01, 5.0)),
                                     consensus=draw(st.booleans()),
                                     sparse=draw(st.booleans()))
    geoms = ([_geometry(draw) for _ in range(n)] if draw(st.booleans())
             else [_geometry(draw)] * n)
    pose = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n)])
    xi_d, xi_d_dot = rng.uniform(-3, 3, (n, 2)), rng.uniform(-1, 1, (n, 2))
    # membership weights: everyone in (None), or some hidden (0), ramping or whole (1)
    shown = draw(st.none() | st.just(rng.choice([0.0, 1.0, rng.uniform()], n)))
    return controller, geoms, pose, xi_d, xi_d_dot, draw(st.floats(0.01, 5.0)), shown


@settings(max_examples=200, deadline=None)
@given(frames())
def test_the_compiled_parts_and_the_whole_step_match_the_vectorised_formulas(frame):
    controller, geoms, pose, xi_d, xi_d_dot, alpha, shown = frame
    step = ControlStep(controller, geoms)
    ell = np.array([g.control_point_m for g in geoms])
    radius = np.array([g.wheel_radius_m for g in geoms])
    base = np.array([g.wheel_base_m for g in geoms])
    limit = np.array([g.max_wheel_speed_rad_s for g in geoms])
    # the vectorised reference
    xi_want = pose[:, :2] + ell[:, None] * np.column_stack([np.cos(pose[:, 2]),
                                                            np.sin(pose[:, 2])])
    u_want = consensus_control(xi_want, xi_d, xi_d_dot, alpha, controller.laplacian, shown)
    v, omega = ddr.unicycle_from_point_velocity(u_want, pose[:, 2], ell)
    want = ddr.saturate_wheels(*ddr.wheels_from_unicycle(v, omega, radius, base), limit)

    xi, heading = step.point(pose)
    np.testing.assert_allclose(xi, xi_want, **TOL)
    np.testing.assert_allclose(heading, np.column_stack([np.cos(pose[:, 2]),
                                                         np.sin(pose[:, 2])]), **TOL)
    u = step.command(xi, xi_d, xi_d_dot, alpha, shown)
    np.testing.assert_allclose(u, u_want, **TOL)
    got = step.wheels(heading, u)
    for a, b in zip(got, want):               # left, right, scale
        np.testing.assert_allclose(a, b, **TOL)
    assert np.all(np.maximum(np.abs(got.left), np.abs(got.right)) <= limit * (1 + 1e-12))
    # the one-call step is the parts in a row, to the bit
    xi1, u1, wheels1, k1 = step.run(pose, xi_d, xi_d_dot, alpha, shown)
    np.testing.assert_array_equal(xi1, xi)
    np.testing.assert_array_equal(u1, u)
    np.testing.assert_array_equal(wheels1, np.column_stack([got.left, got.right]))
    np.testing.assert_array_equal(k1, got.scale)


@st.composite
def cases(draw):
    n = draw(st.integers(1, 24))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    formation = Formation(rng.uniform(-1, 1, (n, 2)),
                          centre=signals.circle(draw(st.floats(0, 2)), draw(finite),
                                                centre=rng.uniform(-1, 1, 2),
                                                phase=draw(finite)),
                          orientation=signals.linear(draw(finite), draw(finite)),
                          scale=signals.linear(draw(st.floats(0.1, 2)), draw(finite)))
    perts = [Perturbation(int(rng.integers(n)), t0, t0 + draw(st.floats(0.1, 5)),
                          tuple(rng.uniform(-1, 1, 2)))
             for t0 in draw(st.lists(st.floats(0, 10), max_size=3))]
    controller = ConsensusController(formation, _topology(draw, rng, n),
                                     draw(st.floats(0.01, 5.0)),
                                     consensus=draw(st.booleans()), perturbations=perts,
                                     sparse=draw(st.booleans()))
    pose = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n)])
    return controller, DdrMapper(_geometry(draw)), draw(st.floats(0, 12)), pose


@settings(max_examples=100, deadline=None)
@given(cases())
def test_the_step_at_t_matches_the_controller_then_the_mapper(case):
    controller, mapper, t, pose = case
    got = ControlStep(controller, mapper.geometry)(t, pose)
    want = mapper.wheels(pose, controller.control(t, mapper.control_point(pose)))
    for a, b in zip(got, want):
        np.testing.assert_allclose(a, b, **TOL)


def test_the_paper_step_saturates_far_robots_and_agrees_there():
    controller = ConsensusController(paper_circle(4), topology.ring(4), 0.25)
    mapper = DdrMapper(DdrGeometry.from_robot())
    pose = np.array([[3.0, 3.0, 0.0], [-3.0, 2.0, 1.0], [0.0, 0.0, 2.0], [1.0, -2.0, -3.0]])
    got = ControlStep(controller, mapper.geometry)(4.0, pose)
    want = mapper.wheels(pose, controller.control(4.0, mapper.control_point(pose)))
    assert got.saturated.any()
    for a, b in zip(got, want):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)


def test_a_transform_formation_is_stepped_too():
    formation = Formation([[0.0, 0.0], [1.0, 0.0]], transform=np.eye(2))
    controller = ConsensusController(formation, topology.complete(2), 0.5)
    mapper = DdrMapper()
    pose = np.array([[0.3, -0.2, 0.4], [1.5, 0.1, -2.0]])
    got = ControlStep(controller)(1.0, pose)
    want = mapper.wheels(pose, controller.control(1.0, mapper.control_point(pose)))
    for a, b in zip(got, want):
        np.testing.assert_allclose(a, b, **TOL)


@pytest.mark.parametrize("call, message", [
    (lambda s: s(1.0, np.zeros((3, 3))), r"poses must have shape \(4, 3\).*\(3, 3\)"),
    (lambda s: s.command(np.zeros((4, 2)), np.zeros((4, 3)), np.zeros((4, 2)), 1.0),
     r"xi_d must have shape \(4, 2\).*\(4, 3\)"),
    (lambda s: s.command(*[np.zeros((4, 2))] * 3, 1.0, np.ones(5)),
     r"shown must have shape \(4,\).*\(5,\)"),
    (lambda s: s.wheels(np.zeros((4, 2)), np.zeros(4)), r"u must have shape \(4, 2\)"),
    (lambda s: s.wheels(np.zeros((4, 3)), np.zeros((4, 2))), r"heading must have shape"),
])
def test_arrays_of_the_wrong_shape_are_refused_naming_the_shape(call, message):
    # the compiled loops do not check bounds: a wrong shape must not reach them
    step = ControlStep(ConsensusController(paper_circle(4), topology.ring(4), 0.25))
    with pytest.raises(ValueError, match=message):
        call(step)


def test_one_geometry_per_robot_is_required_when_several_are_given():
    controller = ConsensusController(paper_circle(4), topology.ring(4), 0.25)
    with pytest.raises(ValueError, match=r"one robot geometry per robot \(4\), got 3"):
        ControlStep(controller, [DdrGeometry.from_robot()] * 3)
