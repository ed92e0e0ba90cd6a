"""Camera exposure latency: the simulated frame handed over at t shows the world at
t - latency and carries that capture time; the run loop predicts the poses forward to the
control time from the commands it sent."""
from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.report.table import formation_error
from mitotiani.robot import load_robot
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ConfigError, parse_config, read_toml
from mitotiani.runner.latency import ForwardPredictor
from mitotiani.runner.starts import random_starts
from mitotiani_sim.session import open_sim_session

from simcases import TEST_CONVERGE_S, run_recorded

PAPER, _, _ = read_toml(None)


def config(duration_s=8.0, pose_mode="fast", **camera):
    d = copy.deepcopy(PAPER)
    d.pop("variants")
    d["experiment"].update(duration_s=duration_s, seed=4, name="test")
    d["stages"]["converge_s"] = TEST_CONVERGE_S
    d["camera"].update(camera)
    # Robots built as described: the camera then sees the bodies' poses themselves (a
    # toleranced fleet's markers sit a few mm off their axles).
    d["simulation"].update(pose_noise_m=0.0, pose_mode=pose_mode, fleet="nominal")
    cfg = parse_config(d, "test.toml")
    check_config(cfg, simulated=True)
    return cfg


@pytest.mark.parametrize("latency", [0.0, 0.02, 0.05, 0.1])
def test_fast_pose_at_t_is_the_world_pose_at_t_minus_latency(latency):
    cfg = config(latency_s=latency)
    session = open_sim_session(cfg, random_starts(cfg))
    world = session.sim
    history = {}                     # world time in µs -> true poses, after every advance
    advance = world.advance

    def recording(dt):
        advance(dt)
        history[world.t_us] = world.poses().copy()
    world.advance = recording
    try:
        first_us = world.t_us
        wheels = np.tile([6.0, 9.0], (cfg.n, 1))     # drive in arcs: the poses change
        checked = 0
        for _ in range(45):
            session.links.send_wheel_speeds(wheels)
            session.links.poll()
            stamp, poses, now = session.source.read()
            assert now == pytest.approx(world.now())
            stamp_us = int(round(stamp * 1e6))
            if stamp_us - first_us < int(round(latency * 1e6)):
                continue             # exposed before the run's first frame: taken at the start
            assert now - stamp == pytest.approx(latency, abs=1e-6)
            np.testing.assert_allclose(poses, history[stamp_us], rtol=0, atol=1e-12)
            checked += 1
        assert checked >= 38
        moved = np.linalg.norm(history[world.t_us][:, :2] - history[min(history)][:, :2], axis=1)
        assert moved.min() > 0.01
    finally:
        session.close()


def test_rendered_frames_carry_capture_and_delivery_times():
    cfg = config(latency_s=0.05, pose_mode="rendered")
    session = open_sim_session(cfg, random_starts(cfg))
    try:
        session.source.read()       # exposed before the first frame: taken at the start
        for _ in range(4):
            frame = session.source.read()
            assert frame.delivered_s == pytest.approx(session.sim.now())
            assert frame.delivered_s - frame.timestamp_s == pytest.approx(0.05, abs=1e-6)
    finally:
        session.close()


@pytest.mark.parametrize("value", [-0.01, 2.0, "fast"])
def test_bad_latency_is_refused_naming_the_key(value):
    with pytest.raises(ConfigError) as info:
        config(latency_s=value)
    assert info.value.key == "camera.latency_s"


@settings(max_examples=60, deadline=None)
@given(v=st.floats(-0.5, 0.5), w=st.floats(-6, 6), theta=st.floats(-np.pi, np.pi),
       lead=st.floats(0.0, 0.2))
def test_prediction_follows_the_arc_of_a_constant_command(v, w, theta, lead):
    pred = ForwardPredictor(1)
    pred.commanded(0.0, np.array([v]), np.array([w]))
    stamp = 0.01
    out = pred(stamp, np.array([[0.3, -0.2, theta]]), np.array([True]), stamp + lead)
    # exact unicycle arc, as chord length times the mid-arc heading: v/w (sin(θ+wτ) − sin θ)
    # cancels catastrophically for tiny w (w = 6e-8 put the oracle itself 1e-9 off)
    half = w * lead / 2
    chord = v * lead * np.sinc(half / np.pi)
    x, y = 0.3 + chord * np.cos(theta + half), -0.2 + chord * np.sin(theta + half)
    # midpoint rule over one segment: error ~ v (w lead)^2 lead / 24
    assert np.hypot(out[0, 0] - x, out[0, 1] - y) <= 1e-9 + abs(v) * (w * lead) ** 2 * lead / 20
    assert np.angle(np.exp(1j * (out[0, 2] - theta - w * lead))) == pytest.approx(0, abs=1e-9)


def test_prediction_uses_the_command_in_effect_over_each_part_of_the_interval():
    pred = ForwardPredictor(1)
    pred.commanded(0.0, np.array([0.2]), np.array([0.0]))
    pred.commanded(0.05, np.array([0.0]), np.array([0.0]))      # stopped at 0.05
    out = pred(0.02, np.zeros((1, 3)), np.array([True]), 0.1)
    assert out[0, 0] == pytest.approx(0.2 * 0.03) and out[0, 1] == pytest.approx(0)


def test_forward_prediction_lowers_the_true_error_under_latency(tmp_path):
    """With 50 ms of camera latency the true (world) error is larger without prediction."""
    ell = load_robot().geometry.control_point_m
    late = {}
    for predict in (False, True):
        rec = run_recorded(config(22.0, latency_s=0.05, predict=predict), tmp_path / str(predict))
        th = rec.poses[: len(rec.data.t)]
        p = th[:, :, :2] + ell * np.stack([np.cos(th[:, :, 2]), np.sin(th[:, :, 2])], -1)
        true_err = np.linalg.norm(p - rec.data.desired, axis=2).mean(axis=1)
        late[predict] = true_err[rec.data.t >= 15.0].mean()
        if predict:
            # the logged error is the predicted one: close to the truth
            assert np.abs(formation_error(rec.data) - true_err)[rec.data.t >= 15.0].mean() < 0.003
    assert late[True] < 0.5 * late[False], late
