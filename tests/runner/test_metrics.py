"""The run metrics (mitotiani.report.metrics) on hand-made logs with known answers."""
from __future__ import annotations

import csv
import math

import numpy as np

from mitotiani.report import metrics, table, write_report
from mitotiani.runner.log import read_run

from synthetic import write_error_run, write_synthetic_run


def test_constant_errors_give_their_offsets_and_the_stage_end(tmp_path):
    # 10x the offset before t = 1 s, the offset after; frames every 0.1 s up to 3.9 s
    offsets = np.array([0.01, 0.02, 0.03])
    write_synthetic_run(tmp_path, "c", offsets)
    m = metrics.run_metrics(read_run(tmp_path, "c"))
    for o, a, s in zip(offsets, m.agents, m.shape_agents):
        assert math.isclose(a.tracking_mean, o) and math.isclose(a.steady_mean, o)
        assert a.convergence_s == 1.0               # the first frame of the tracking stage
        # trapezoid: 10o over [0, 0.9], the ramp 10o -> o over 0.1 s, o over [1, 3.9]
        assert math.isclose(a.integral_m_s, (9.0 + 0.55 + 2.9) * o)
        # errors along x: the mean error is (mean o, 0), the shape error |o - mean o|
        assert math.isclose(s.tracking_mean, abs(o - offsets.mean()), abs_tol=1e-15)
        assert math.isnan(a.peak) and math.isnan(a.recovery_s)
    assert math.isclose(m.formation.tracking_mean, offsets.mean())
    assert m.formation.convergence_s == 1.0
    assert m.perturbed is None
    # stage 1 (t < 1 s) ends 10x off: not within 2x the steady error
    assert math.isclose(m.stage_end, 10 * offsets.mean()) and not m.ends_converged


def test_the_stage_end_is_the_last_half_second_of_stage_one(tmp_path):
    t = np.arange(0.0, 4.0, 0.1)
    ex = np.where(t < 2.0, 0.05, 0.01)[:, None] * np.ones((1, 2))
    ex[(t > 1.3) & (t < 2.0)] = 0.015          # the end of stage 1 (its last 0.5 s): near steady
    write_error_run(tmp_path, "s", t, ex, converge_s=2.0)
    m = metrics.run_metrics(read_run(tmp_path, "s"))
    assert math.isclose(m.stage_end, 0.015) and m.ends_converged


def test_an_equal_offset_has_no_shape_error(tmp_path):
    write_synthetic_run(tmp_path, "e", np.array([0.02] * 4))
    m = metrics.run_metrics(read_run(tmp_path, "e"))
    assert m.shape.tracking_mean < 1e-15 and m.shape.integral_m_s < 1e-15


def _perturbed_run(tmp_path):
    """Agent 2 sits 10 mm off; 0.3 m off while forced (2 <= t < 2.5), 50 mm off for 0.5 s
    after it, then 10 mm again; the others 10 mm throughout the tracking stage."""
    t = np.arange(60) / 10.0
    ex = np.full((len(t), 3), 0.01)
    ex[t < 1.0] = 0.5                                  # convergence stage
    ex[(t >= 2.0) & (t < 2.5), 2] = 0.3
    ex[(t >= 2.5) & (t < 3.0), 2] = 0.05
    pert = {"agent": 2, "t0": 2.0, "t1": 2.5, "reference": [0.0, 0.0]}
    write_error_run(tmp_path, "p", t, ex, converge_s=1.0, perturbation=pert)
    return read_run(tmp_path, "p")


def test_perturbation_peak_and_recovery(tmp_path):
    m = metrics.run_metrics(_perturbed_run(tmp_path))
    a = m.agents[2]
    assert m.perturbed == 2
    assert math.isclose(a.peak, 0.3) and math.isclose(a.before, 0.01)
    assert math.isclose(a.recovery_s, 0.5)             # back to 10 mm at t = 3.0
    assert a.convergence_s == 1.0                      # judged before t0 only
    # the formation: (0.01 + 0.01 + 0.05) / 3 = 23.3 mm > 2 x 10 mm until t = 3.0 too
    assert math.isclose(m.formation.peak, (0.01 + 0.01 + 0.3) / 3)
    assert math.isclose(m.formation.recovery_s, 0.5)
    # an agent that never left its band recovered at once
    assert m.agents[0].recovery_s == 0.0 and math.isclose(m.agents[0].peak, 0.01)


def test_never_settling_is_infinite():
    t = np.arange(10.0)
    x = np.r_[np.ones(9) * 0.01, 1.0]
    assert metrics.settle_time(t, x, 0.02) == math.inf
    assert metrics.settle_time(t, np.full(10, 0.01), 0.02) == 0.0
    assert metrics.settle_time(t, np.r_[1.0, np.full(9, np.nan)], 0.02) == 1.0
    assert math.isnan(metrics.settle_time(t, x, float("nan")))


def test_unseen_frames_are_left_out_of_every_metric(tmp_path):
    write_synthetic_run(tmp_path, "h", np.array([0.01, 0.02]), hidden=(1, 2.0, 3.0))
    m = metrics.run_metrics(read_run(tmp_path, "h"))
    assert math.isclose(m.agents[1].tracking_mean, 0.02)
    assert math.isclose(m.agents[1].steady_mean, 0.02)
    # while agent 2 is hidden the mean error is agent 1's own: no shape error for it
    assert np.isfinite(m.shape.tracking_mean)


def test_the_report_shows_the_metrics(tmp_path):
    write_synthetic_run(tmp_path, "full", np.array([0.01, 0.02, 0.03, 0.04]))
    run = _perturbed_run(tmp_path)
    paths = write_report(tmp_path / "report", [read_run(tmp_path, "full"), run])
    rows = list(csv.DictReader(paths["table_csv"].open()))
    assert [k for k in rows[0] if k.startswith("agent")] == [f"agent {i}_m" for i in range(1, 5)]
    assert float(rows[0]["formation_convergence_s"]) == 1.0
    assert math.isclose(float(rows[0]["steady agent 3_m"]), 0.03)
    assert math.isclose(float(rows[1]["perturbed_recovery_s"]), 0.5)
    assert math.isclose(float(rows[1]["perturbed_peak_m"]), 0.3)
    assert rows[1]["steady agent 4_m"] == "nan"        # a 3-robot run in a 4-robot table
    md = paths["table_md"].read_text()
    assert "## Formation metrics" in md and "## Per-agent metrics" in md
    assert "| full | 10.0 |" not in md                  # steady is the mean over agents: 25.0
    assert "| full | 25.0 | 1.00 | yes |" in md
    pert = table.perturbation_row(run)
    assert math.isclose(pert.agent_recovery_s, 0.5) and math.isclose(pert.agent_peak, 0.3)
