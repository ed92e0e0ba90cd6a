"""The two stages of an experiment: the convergence stage's own reference and gain
(mitotiani.control.stages), and that the paper config's stage 1 really converges."""
from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from mitotiani.config import ConfigError, parse_config
from mitotiani.control.consensus import ConsensusController, Perturbation
from mitotiani.control.formation import paper_circle
from mitotiani.control.stages import StagedReference
from mitotiani.control.topology import from_config
from mitotiani.report.metrics import run_metrics
from mitotiani.report.table import formation_error
from mitotiani.runner.checks import check_config, start_area, top_speed

from simcases import PAPER, config, run_recorded

ALPHA = 0.25


def controller(perturbations=()):
    return ConsensusController(paper_circle(4), from_config("ring", 4), ALPHA,
                               perturbations=perturbations)


def test_one_gain_track_mode_is_the_controller_itself():
    ctrl = controller()
    stages = StagedReference(ctrl, 5.0, "track", ALPHA)
    for t in (0.0, 2.5, 4.99, 5.0, 17.3):
        xi_d, xi_d_dot, gain = stages.at(t)
        want, want_dot = ctrl.reference(t)
        assert np.array_equal(xi_d, want) and np.array_equal(xi_d_dot, want_dot)
        assert gain == ALPHA


def test_track_mode_converges_with_its_own_gain_then_tracks_with_alpha():
    stages = StagedReference(controller(), 5.0, "track", 2.0)
    assert stages.at(4.9)[2] == 2.0 and stages.at(5.0)[2] == ALPHA


def test_held_mode_holds_the_pose_where_tracking_starts():
    ctrl = controller()
    stages = StagedReference(ctrl, 5.0, "held", 2.0)
    start, start_dot = ctrl.reference(5.0)
    for t in (0.0, 3.0, 4.999):
        xi_d, xi_d_dot, gain = stages.at(t)
        assert np.array_equal(xi_d, start) and not xi_d_dot.any() and gain == 2.0
    xi_d, xi_d_dot, gain = stages.at(5.0)      # no jump in ξ_D; ξ̇_D starts at once
    assert np.array_equal(xi_d, start) and np.array_equal(xi_d_dot, start_dot)
    assert gain == ALPHA


def test_a_perturbation_inside_the_held_stage_still_forces_its_agent():
    ctrl = controller([Perturbation(2, 1.0, 2.0, (0.0, 0.0))])
    xi_d, xi_d_dot, _ = StagedReference(ctrl, 5.0, "held", 2.0).at(1.5)
    assert np.array_equal(xi_d[2], [0.0, 0.0]) and not xi_d_dot.any()


@pytest.mark.parametrize("key, value", [("converge_mode", "wait"), ("converge_alpha", 0.0),
                                        ("converge_alpha", -1.0)])
def test_bad_stage_settings_are_refused_by_key(key, value):
    d = copy.deepcopy(PAPER)
    d["stages"][key] = value
    with pytest.raises(ConfigError) as info:
        parse_config(d, "stages.toml")
    assert info.value.key == f"stages.{key}"


def test_paper_config_converges_in_its_own_stage():
    cfg = parse_config(copy.deepcopy(PAPER), "paper.toml")
    assert cfg.stages.converge_mode == "track" and cfg.stages.converge_alpha == 2.0
    assert cfg.controller.alpha == ALPHA


# The paper config as shipped (its 10 s stage at gain 2/s) on the seeds whose formation
# converged last under the former 5 s stage (6.6 and 6.9 s of seeds 1-12) and on seed 11,
# in fast mode, with 6 s of tracking after it.
@pytest.mark.parametrize("seed", [2, 5, 11])
@pytest.mark.parametrize("topology, consensus", [("full", True), ("ring", True),
                                                 ("tree", True), ("full", False)])
def test_stage_one_ends_converged(tmp_path, topology, consensus, seed):
    cfg = config(PAPER["stages"]["converge_s"] + 6.0, topology=topology, seed=seed,
                 stages=dict(PAPER["stages"]))
    cfg = dataclasses.replace(cfg, controller=dataclasses.replace(cfg.controller,
                                                                  consensus=consensus))
    data = run_recorded(cfg, tmp_path).data
    metrics = run_metrics(data)
    steady = metrics.formation.steady_mean              # last half of the tracking stage
    assert formation_error(data)[0] > 20 * steady        # it had far to go
    assert metrics.ends_converged, (metrics.stage_end, steady)


def test_the_paper_stage_is_long_enough_for_the_farthest_start():
    """The rule docs/experiments.md gives for stage 1: the farthest a start can lie from
    any place of the formation, at the robot's top speed, plus 4 time constants of the
    stage gain's tail."""
    cfg = parse_config(copy.deepcopy(PAPER), "paper.toml")
    hx, hy = start_area(cfg)
    f = cfg.formation
    farthest = np.hypot(hx, hy) + f.center_amplitude_m + f.radius_m
    speed = min(top_speed(r) for r in cfg.robots)
    assert cfg.converge_s >= farthest / speed + 4.0 / cfg.stages.converge_alpha


def test_held_stage_logs_a_still_reference_that_tracking_starts_from(tmp_path):
    cfg = config(6.0, stages={"converge_mode": "held"})
    data = run_recorded(cfg, tmp_path).data
    xd = data.desired
    held = data.t < cfg.converge_s
    assert np.array_equal(xd[held], np.broadcast_to(xd[0], xd[held].shape))
    assert not data.col("vxd")[held].any() and not data.col("vyd")[held].any()
    first = np.flatnonzero(~held)[0]
    # the formation moves < 0.4 m/s: one frame after the switch it is within 15 mm
    assert np.abs(xd[first] - xd[0]).max() < 0.015


def test_a_stage_gain_the_sampled_loop_cannot_hold_is_refused_by_key():
    # 30 Hz, 50 ms latency + one frame: 3 frames of delay hold k + λ_max(L) < 13.4 1/s;
    # the full graph of 4 has λ_max = 4.
    d = copy.deepcopy(PAPER)
    d["stages"]["converge_alpha"] = 12.0
    with pytest.raises(ConfigError) as info:
        check_config(parse_config(d, "stages.toml"))
    assert info.value.key == "stages.converge_alpha"
    d["stages"]["converge_alpha"] = 9.0
    check_config(parse_config(d, "stages.toml"))
