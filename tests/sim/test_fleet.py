"""A toleranced fleet: each robot drawn as built, reproducibly from the seed, within its
description's tolerances; the plant runs the builds; the host keeps the description."""
from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.robot import Tolerances, load_robot
from mitotiani.runner.config import parse_config, read_toml
from mitotiani.runner.starts import random_starts
from mitotiani_sim.camera import CameraModel
from mitotiani_sim.fleet import (RobotBuild, RobotStreams, WheelBuild, draw_build, draw_fleet,
                                 marker_heights, marker_offsets, marker_poses)
from mitotiani_sim.plant import Plant
from mitotiani_sim.session import open_sim_session


@pytest.fixture(scope="module")
def described():
    return load_robot()


def test_draws_repeat_for_a_seed_and_adding_a_robot_keeps_the_others(described):
    assert draw_fleet(described, 4, seed=5) == draw_fleet(described, 4, seed=5)
    assert draw_fleet(described, 5, seed=5)[:4] == draw_fleet(described, 4, seed=5)
    assert draw_fleet(described, 4, seed=6) != draw_fleet(described, 4, seed=5)
    a, b = draw_fleet(described, 2, seed=5)
    assert a != b


@pytest.mark.parametrize("distribution", ["normal", "uniform"])
def test_draws_stay_within_their_tolerances(described, distribution):
    robot = dataclasses.replace(described, tolerances=dataclasses.replace(
        described.tolerances, distribution=distribution))
    tol, g, m = robot.tolerances, robot.geometry, robot.motor
    builds = [draw_build(robot, seed, i) for seed in range(50) for i in range(4)]

    def within(values, nominal, half_width):
        values = np.asarray(values)
        assert np.all(np.abs(values - nominal) <= half_width * (1 + 1e-12))
        assert values.std() > 0.1 * half_width     # and they do spread

    wheels = [w for b in builds for w in b.wheels]
    within([w.radius_m for w in wheels], g.wheel_radius_m, tol.wheel_radius_m)
    within([b.wheel_base_m for b in builds], g.wheel_base_m, tol.wheel_base_m)
    within([w.motor.back_emf_v_s_rad for w in wheels], m.back_emf_v_s_rad, tol.back_emf_rel * m.back_emf_v_s_rad)
    within([w.motor.resistance_ohm for w in wheels], m.resistance_ohm, tol.resistance_rel * m.resistance_ohm)
    within([w.motor.coulomb_n_m for w in wheels], m.coulomb_n_m, tol.friction_rel * m.coulomb_n_m)
    within([w.motor.gear_efficiency for w in wheels], m.gear_efficiency, tol.gear_efficiency_rel * m.gear_efficiency)
    within([b.marker.dx_m for b in builds], 0.0, tol.marker_offset_m)
    within([b.marker.dy_m for b in builds], 0.0, tol.marker_offset_m)
    within([b.marker.rotation_rad for b in builds], 0.0, tol.marker_rotation_rad)
    within([b.marker.dz_m for b in builds], 0.0, tol.marker_height_m)
    within([b.left.motor.battery_v for b in builds], m.battery_v, tol.battery_v)
    within([b.battery_internal_ohm for b in builds], m.battery_internal_ohm,
           tol.battery_internal_rel * m.battery_internal_ohm)
    within([w.rolling_resistance for w in wheels], robot.tyre.rolling_resistance,
           tol.rolling_resistance_rel * robot.tyre.rolling_resistance)
    assert all(b.left.motor.battery_v == b.right.motor.battery_v for b in builds)   # one pack
    # What the firmware is told stays as described: only the toleranced values move.
    assert {dataclasses.replace(w.motor, back_emf_v_s_rad=0, resistance_ohm=0, coulomb_n_m=0,
                                viscous_n_m_s_rad=0, gear_efficiency=0, battery_v=0) for w in wheels} == {
        dataclasses.replace(m, back_emf_v_s_rad=0, resistance_ohm=0, coulomb_n_m=0,
                            viscous_n_m_s_rad=0, gear_efficiency=0, battery_v=0)}


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 6), block=st.integers(1, 9),
       frames=st.integers(1, 25))
def test_each_robots_noise_is_its_own_stream(seed, n, block, frames):
    """Robot i's draws are its own generator's, row by row, whatever the block size and
    however many robots there are."""
    fewer, more = RobotStreams(seed, 7, n, 3, block), RobotStreams(seed, 7, n + 1, 3, 4)
    own = [np.random.default_rng(np.random.SeedSequence([seed, 7, i])) for i in range(n)]
    for _ in range(frames):
        a, b = fewer.normal(), more.normal()
        assert a.shape == (n, 3) and b.shape == (n + 1, 3)
        np.testing.assert_array_equal(a, b[:n])
        np.testing.assert_array_equal(a, [g.standard_normal(3) for g in own])


def test_zero_tolerances_build_the_description(described):
    exact = dataclasses.replace(described, tolerances=Tolerances())
    assert draw_fleet(exact, 3, seed=1) == [RobotBuild.nominal(exact)] * 3
    assert marker_offsets(draw_fleet(exact, 3, seed=1)) is None


def _drive(robot, builds, duty, seconds=1.0):
    plant = Plant(robot, np.zeros((len(builds), 3)), builds=builds)
    for j in range(int(seconds * 100)):
        plant.step(np.full((len(builds), 2), duty), j * 10_000, 10_000)
    return plant


def test_a_build_is_the_plant_of_the_description_it_was_drawn_as(described):
    """Per-wheel constants carry a build exactly: a robot built with the values of another
    description moves as that description's plant does."""
    motor = dataclasses.replace(described.motor, back_emf_v_s_rad=0.0033, resistance_ohm=6.9,
                                coulomb_n_m=3.1e-4, gear_efficiency=0.74)
    # (its tyres roll freely: their load comes from the mass share, which the radius moves)
    other = dataclasses.replace(described, motor=motor, geometry=dataclasses.replace(
        described.geometry, wheel_radius_m=0.0213, wheel_base_m=0.096),
        tyre=dataclasses.replace(described.tyre, rolling_resistance=0.0))
    wheel = WheelBuild(0.0213, motor)
    built = _drive(described, [RobotBuild(wheel, wheel, 0.096, RobotBuild.nominal(described).marker,
                                          described.motor.battery_internal_ohm)], 0.6)
    ref = _drive(other, [RobotBuild.nominal(other)], 0.6)
    np.testing.assert_array_equal(built.pose, ref.pose)
    np.testing.assert_array_equal(built.x, ref.x)


def test_toleranced_robots_answer_the_same_duty_differently(described):
    """Same duty on every wheel: unequal motors give unequal wheel speeds, unequal wheels
    a curved path, and no two robots the same."""
    builds = draw_fleet(described, 4, seed=3)
    plant = _drive(described, builds, 0.6)
    speeds = plant.wheel_speeds()                       # (4, 2) rad/s at the wheels
    assert np.ptp(speeds) / speeds.mean() > 0.01        # a few % between motors
    heading = plant.pose[:, 2]
    assert np.all(np.abs(heading) > 1e-3)               # every robot curves ...
    assert len(set(np.round(heading, 6))) == 4          # ... its own way
    nominal = _drive(described, [RobotBuild.nominal(described)] * 4, 0.6)
    assert np.all(nominal.pose[:, 2] == 0.0) and np.ptp(nominal.wheel_speeds()) == 0.0


def test_markers_sit_on_the_body_where_they_were_glued():
    poses = np.array([[1.0, 2.0, 0.0], [1.0, 2.0, np.pi / 2]])
    off = np.array([[0.003, -0.002, 0.03]] * 2)
    seen = marker_poses(poses, off)
    np.testing.assert_allclose(seen[0], [1.003, 1.998, 0.03])
    np.testing.assert_allclose(seen[1], [1.002, 2.003, np.pi / 2 + 0.03])


def _run_config(fleet: str, pose_mode: str = "rendered"):
    data, _, _ = read_toml(None)
    data = copy.deepcopy(data)
    data.pop("variants")
    data["experiment"].update(duration_s=8.0, seed=4, name="fleet")
    data["stages"]["converge_s"] = 5.0
    data["simulation"].update(fleet=fleet, pose_mode=pose_mode)
    return parse_config(data, "fleet.toml")


def test_the_host_keeps_the_description_and_the_world_runs_the_builds(described):
    run = _run_config("toleranced")
    session = open_sim_session(run, random_starts(run))
    try:
        world = session.sim
        builds = draw_fleet(described, run.n, run.seed)
        # The host's side: config, links and firmware all hold the description as loaded.
        assert all(r.description == described for r in run.robots)
        assert all(r.description == described for r in session.links.robots)
        assert world.robot == described
        # The world's plant runs the draws, and the run's meta records them.
        assert world.plant.builds == tuple(builds)
        assert session.mode["fleet"] == "toleranced"
        assert session.mode["builds"] == [b.to_dict() for b in builds]
        # The rendered camera draws each plate at its own height ...
        np.testing.assert_array_equal(session.source.renderer._heights, marker_heights(described, builds))
        assert session.source.parallax is None
    finally:
        session.close()


def test_fast_mode_sees_the_markers_as_the_rendered_camera_would(described):
    """... and fast mode moves the pose by the same perspective error, analytically."""
    run = _run_config("toleranced", pose_mode="fast")
    session = open_sim_session(run, random_starts(run))
    try:
        builds = draw_fleet(described, run.n, run.seed)
        truth = session.sim.poses()
        camera = CameraModel.from_config({"width": run.camera.width, "height": run.camera.height})
        on_body = marker_poses(truth, marker_offsets(builds))
        seen = session.source._seen(truth)
        np.testing.assert_allclose(seen[:, :2], camera.seen_on_plane(
            on_body[:, :2], marker_heights(described, builds), described.geometry.height_m))
        np.testing.assert_array_equal(seen[:, 2], on_body[:, 2])
    finally:
        session.close()


def test_a_nominal_fleet_is_built_as_described(described):
    run = _run_config("nominal")
    session = open_sim_session(run, random_starts(run))
    try:
        assert session.sim.plant.builds is None
        assert session.source.parallax is None and session.source.markers is None
        assert np.all(session.source.renderer._heights == described.geometry.height_m)
        assert session.mode["fleet"] == "nominal" and "builds" not in session.mode
    finally:
        session.close()


def test_the_fleet_key_defaults_to_toleranced_and_names_a_bad_value():
    data, _, _ = read_toml(None)
    assert parse_config(copy.deepcopy(data), "paper.toml").simulation.fleet == "toleranced"
    data = copy.deepcopy(data)
    data["simulation"]["fleet"] = "identical"
    with pytest.raises(ValueError, match=r"simulation\.fleet"):
        parse_config(data, "paper.toml")
