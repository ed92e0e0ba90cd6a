"""The run loop in lockstep against the simulated world (SIL firmware, modelled links and
plant): convergence, determinism and the fault cases, judged from the world's true state."""
from __future__ import annotations

import numpy as np
import pytest

from mitotiani.report.table import formation_error
from mitotiani.robot import load_robot
from mitotiani.runner.log import STAGE_TRACK

from simcases import ONE_GAIN_STAGES, config, events, first_time, run_recorded

ALPHA = 0.25
# Residual tracking error once converged: radio latency (25-40 ms) and one frame of delay
# at the formation's speed, the PID's lag and 1 mm pose noise give a few mm; 15 mm bound.
TRACKING_BOUND_M = 0.015
REACHED_BY_S = 22.0


@pytest.fixture(scope="module")
def converged(tmp_path_factory):
    # The decay at α from t = 5 s below needs the one-gain protocol in stage 1 too.
    return run_recorded(config(26.0, stages=ONE_GAIN_STAGES), tmp_path_factory.mktemp("conv"))


def test_formation_reaches_and_keeps_the_error_bound(converged):
    data = converged.data
    form = formation_error(data)
    t = data.t
    # the error really had to converge from the random starts
    assert form[0] > 20 * TRACKING_BOUND_M
    # eq. 9: after the convergence stage every error mode decays at least like exp(-α t);
    # the common mode decays exactly so. Allow 25 % and the residual bound on top.
    k5 = np.searchsorted(t, 5.0)
    track = t >= 5.0
    envelope = 1.25 * form[k5] * np.exp(-ALPHA * (t - t[k5])) + TRACKING_BOUND_M
    assert np.all(form[track] <= envelope[track])
    # reaches and keeps: at every frame from REACHED_BY_S on, not only on average
    late = t >= REACHED_BY_S
    assert late.sum() > 60
    assert np.nanmax(form[late]) < TRACKING_BOUND_M, np.nanmax(form[late])
    # every robot was seen and commanded throughout
    assert np.all(data.col("seen") == 1)
    assert np.all(data.col("link_ok")[data.t > 1.0] == 1)


def test_measured_positions_match_the_true_world(converged):
    """The logged measurement is the control point of the true robot (fast mode: + noise)."""
    data, truth = converged.data, converged.poses
    ell = load_robot().geometry.control_point_m
    p_true = truth[:, :, :2] + ell * np.stack([np.cos(truth[:, :, 2]), np.sin(truth[:, :, 2])], -1)
    err = np.linalg.norm(data.measured - p_true[: len(data.t)], axis=2)
    assert np.median(err) < 0.005


def test_same_seed_gives_the_same_log_twice(tmp_path):
    cfg = config(6.0, seed=11)
    a = run_recorded(cfg, tmp_path / "a")
    b = run_recorded(cfg, tmp_path / "b")
    log_a = (tmp_path / "a" / "test.bin").read_bytes()
    assert log_a == (tmp_path / "b" / "test.bin").read_bytes()
    assert (tmp_path / "a" / "test.events.jsonl").read_bytes() == \
        (tmp_path / "b" / "test.events.jsonl").read_bytes()
    run_recorded(config(6.0, seed=12), tmp_path / "c")
    assert (tmp_path / "c" / "test.bin").read_bytes() != log_a
    assert len(a.data.t) == len(b.data.t) > 100


def test_same_seed_gives_the_same_log_with_rendered_frames(tmp_path):
    """Renderer noise, JPEG artefacts and the detector are all seeded or deterministic."""
    cfg = config(6.0, seed=4, pose_mode="rendered")
    run_recorded(cfg, tmp_path / "a")
    run_recorded(cfg, tmp_path / "b")
    assert (tmp_path / "a" / "test.bin").read_bytes() == (tmp_path / "b" / "test.bin").read_bytes()


@pytest.mark.parametrize("pose_mode", ["fast", "rendered"])
def test_occluded_marker_stops_that_robot_and_it_resumes(tmp_path, pose_mode):
    """Rendered: the marker is covered in the frame and the host's localizer loses it."""
    t0, t1 = 6.0, 8.0
    cfg = config(11.0, pose_mode=pose_mode,
                 faults=[{"kind": "occlude", "agent": "r2", "t0": t0, "t1": t1}])
    rec = run_recorded(cfg, tmp_path)
    data, t = rec.data, rec.data.t
    # the localizer may coast a few frames before it declares the robot lost
    hidden = (t >= t0 + 0.2) & (t < t1 - 0.05)
    assert np.all(data.col("seen")[hidden, 1] == 0)
    assert np.all(data.col("wl_cmd")[hidden, 1] == 0) and np.all(data.col("wr_cmd")[hidden, 1] == 0)
    # the true wheels of robot 2 stop within a few tenths of a second ...
    stopped = np.abs(rec.wheels[:, 1]).max(axis=1) < 0.2
    assert first_time(rec.t, stopped, after=t0) < t0 + 0.6
    assert np.all(stopped[(rec.t > t0 + 0.7) & (rec.t < t1)])
    # ... while the others keep tracking, their error still shrinking
    others = np.delete(data.err, 1, axis=1)
    assert np.nanmean(others[(t > t1 - 0.5) & (t < t1)]) < np.nanmean(others[(t > t0) & (t < t0 + 0.5)])
    assert np.all(np.abs(rec.wheels[(rec.t > t0) & (rec.t < t1)][:, [0, 2, 3]]).max(axis=(1, 2)) > 0.5)
    # robot 2 resumes when seen again and its error decreases
    assert [e["t"] for e in events(data, "marker_lost", "r2")] and events(data, "marker_found", "r2")
    after = t > t1 + 0.5
    assert np.abs(rec.wheels[(rec.t > t1 + 0.5), 1]).max() > 0.5
    err2 = data.err[:, 1]
    # the first frame exposed after t1 reaches the host one camera latency later
    back = (t >= t1) & np.isfinite(err2)
    assert t[back][0] <= t1 + cfg.camera.latency_s + 2 / cfg.camera.fps
    assert err2[after][-1] < err2[back][0]


def test_link_drop_stops_the_robot_reconnects_and_it_rejoins(tmp_path):
    t0, t1 = 5.0, 7.0
    rec = run_recorded(config(13.0, faults=[{"kind": "link_drop", "agent": "r2", "t0": t0, "t1": t1}]),
                       tmp_path)
    data = rec.data
    watchdog_s = 0.300
    # the robot's own watchdog stops it: true wheel speeds ~0 within watchdog + braking
    stopped = np.abs(rec.wheels[:, 1]).max(axis=1) < 0.2
    t_stop = first_time(rec.t, stopped, after=t0)
    assert t_stop < t0 + watchdog_s + 0.25, t_stop
    # the others never stopped
    assert np.all(np.abs(rec.wheels[(rec.t > t0) & (rec.t < t1)][:, [0, 2, 3]]).max(axis=(1, 2)) > 0.5)
    # the host reported the drop, then the reconnection
    lost = [e for e in data.events if e["robot"] == "r2" and e["kind"] == "link_lost"]
    ready = [e for e in data.events if e["robot"] == "r2" and e["kind"] == "link_ready"
             and e["t"] > t0]
    assert lost and t0 < lost[0]["t"] < t1 + 0.5
    assert ready and ready[0]["t"] < t1 + 3.0
    # and the robot rejoins: it moves again and its error comes back down
    t_back = ready[0]["t"]
    assert np.abs(rec.wheels[rec.t > t_back + 0.5, 1]).max() > 0.5
    err = data.err[:, 1]
    assert err[-1] < np.nanmax(err[(data.t > t0) & (data.t < t_back + 0.5)])
    assert data.col("reconnects")[-1, 1] >= 1 and data.col("drops")[-1, 1] >= 1


def test_interrupted_run_stops_every_robot_and_leaves_a_complete_log(tmp_path):
    rec = run_recorded(config(10.0), tmp_path, interrupt_at=3.0)
    assert rec.interrupted
    data = rec.data
    assert data.t[-1] >= 3.0 - 1e-9 and data.t[-1] < 3.1
    assert np.all(np.isfinite(data.col("t")))
    assert np.all(data.stage[data.t >= 5.0] == STAGE_TRACK)  # (none: stopped at 3 s)
    kinds = [e["kind"] for e in data.events]
    assert kinds[-2:] == ["interrupted", "end"] or kinds[-1] == "end" and "interrupted" in kinds
    assert data.events[-1]["interrupted"] is True
    # the robots were moving, and every one was stopped
    assert np.abs(rec.wheels[-1]).max() > 0.5
    assert np.abs(rec.final_wheels).max() < 0.2
