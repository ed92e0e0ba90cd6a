"""Reports from hand-made logs: the table averages the tracking stage only, per agent."""
from __future__ import annotations

import csv
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani.report import table, write_report
from mitotiani.report.video import topdown_video
from mitotiani.runner.log import COLUMNS, read_run

from synthetic import write_synthetic_run


def test_log_reads_back_with_robot_axis(tmp_path):
    write_synthetic_run(tmp_path, "a", np.array([0.01, 0.02, 0.03]))
    run = read_run(tmp_path, "a")
    assert run.table.shape == (40, 3, len(COLUMNS))
    assert run.robots == ["r1", "r2", "r3"]
    assert np.allclose(run.t, np.arange(40) / 10)
    assert np.array_equal(run.col("robot")[0], [0, 1, 2])


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(0.0, 0.5), min_size=1, max_size=6))
def test_table_means_are_the_tracking_stage_offsets(tmp_path_factory, offsets):
    out = tmp_path_factory.mktemp("run")
    write_synthetic_run(out, "r", np.array(offsets))
    row = table.error_row(read_run(out, "r"))
    # the convergence stage has 10x larger errors: any leak of it would show here
    assert np.allclose(row.per_agent, offsets, atol=1e-12)
    assert math.isclose(row.formation, float(np.mean(offsets)), abs_tol=1e-12)
    assert row.frames == 30


def test_unseen_frames_are_left_out_of_the_mean(tmp_path):
    write_synthetic_run(tmp_path, "h", np.array([0.01, 0.02]), hidden=(1, 2.0, 3.0))
    run = read_run(tmp_path, "h")
    row = table.error_row(run)
    assert np.allclose(row.per_agent, [0.01, 0.02])
    assert row.frames == 30
    form = table.formation_error(run)
    hidden = (run.t >= 2.0) & (run.t < 3.0)
    assert np.allclose(form[hidden], 0.01)          # only agent 1 counted while 2 is hidden


def test_write_report_gives_tables_and_figures(tmp_path):
    for name in ("full", "ring"):
        write_synthetic_run(tmp_path, name, np.array([0.01, 0.02, 0.03, 0.04]))
    pert = {"agent": 2, "t0": 2.0, "t1": 2.5, "reference": [0.0, 0.0]}
    write_synthetic_run(tmp_path, "pert_c", np.array([0.01] * 4), perturbation=pert)
    write_synthetic_run(tmp_path, "pert_n", np.array([0.02] * 4), perturbation=pert,
                        consensus=False)
    runs = [read_run(tmp_path, n) for n in ("full", "ring", "pert_c", "pert_n")]
    paths = write_report(tmp_path / "report", runs)
    for key in ("table_md", "table_csv", "trajectories", "error_norm", "perturbation"):
        assert paths[key].is_file() and paths[key].stat().st_size > 0, key
    rows = list(csv.DictReader(paths["table_csv"].open()))
    assert [r["run"] for r in rows] == ["full", "ring", "pert_c", "pert_n"]
    assert [k for k in rows[0] if k.startswith("agent")] == [f"agent {i}_m" for i in range(1, 5)]
    assert math.isclose(float(rows[0]["formation_m"]), 0.025)
    md = paths["table_md"].read_text()
    assert "t ≥ 1 s" in md and "| pert_n | no | r3 |" in md
    assert np.isfinite([float(r["formation_m"]) for r in rows]).all()
    # each log exported beside its records
    assert paths["logs"] == tmp_path
    for name in ("full", "ring", "pert_c", "pert_n"):
        assert (tmp_path / f"{name}.csv").is_file() and (tmp_path / f"{name}.parquet").is_file()


def test_topdown_video_has_the_frames(tmp_path):
    import cv2
    write_synthetic_run(tmp_path, "v", np.array([0.01, 0.02]), duration_s=3.0)
    path = topdown_video(read_run(tmp_path, "v"), tmp_path / "v.mp4", seconds=2.0)
    cap = cv2.VideoCapture(str(path))
    count = 0
    while cap.read()[0]:
        count += 1
    assert count == 20


def test_a_log_torn_by_a_crash_reads_back_whole_frames(tmp_path):
    """A process killed mid-write leaves part of a frame; the reader keeps whole frames."""
    write_synthetic_run(tmp_path, "torn", np.array([0.01, 0.02, 0.03]))
    path = tmp_path / "torn.bin"
    data = path.read_bytes()
    row = len(COLUMNS) * 8
    path.write_bytes(data + data[-3 * row:-2 * row] + data[-row:][:17])   # 1 row and a bit
    run = read_run(tmp_path, "torn")
    assert run.table.shape[:2] == (40, 3)
    assert np.isfinite(run.t).all()
    assert run.torn_bytes == row + 17
