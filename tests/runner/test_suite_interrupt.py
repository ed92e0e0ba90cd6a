"""Ctrl-C in the middle of a job: the run under way stops, its log is complete, and the
report covers the runs that did run. A kill: the log is whole up to the frame it cut."""
from __future__ import annotations

import copy
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from mitotiani.report.__main__ import main as report_main
from mitotiani.runner.config import parse_config
from mitotiani.runner.log import COLUMNS, read_run
from mitotiani.runner.suite import run_suite
from mitotiani_sim.session import open_sim_session

from simcases import PAPER, TEST_CONVERGE_S


def test_ctrl_c_in_the_second_run_reports_both(tmp_path):
    d = copy.deepcopy(PAPER)
    d["experiment"].update(duration_s=7.0, seeds=1)
    d["stages"]["converge_s"] = TEST_CONVERGE_S
    d["simulation"]["pose_mode"] = "fast"
    d["variants"] = [{"name": "first"}, {"name": "second", "consensus": False}]
    cfg = parse_config(d, "test.toml")

    def interrupting_session(run, starts):
        session = open_sim_session(run, starts)
        if run.name == "second":
            read = session.source.read

            def read_then_interrupt():
                if session.sim.now() > 6.0:
                    raise KeyboardInterrupt
                return read()
            session.source.read = read_then_interrupt
        return session

    with pytest.raises(KeyboardInterrupt):
        run_suite(cfg, interrupting_session, tmp_path, show_progress=False)
    second = read_run(tmp_path / "logs", "second")
    assert 5.5 < second.t[-1] < 6.1
    assert second.events[-1]["kind"] == "end" and second.events[-1]["interrupted"]
    rows = (tmp_path / "table.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["first", "second"]
    assert np.isfinite(float(rows[2].split(",")[-2]))      # tracking frames from 5 s to 6 s


KILLED = """
[experiment]
name = "killed"
duration_s = 600.0
seed = 3

[simulation]
pose_mode = "fast"

[[robots]]
name = "a"
marker_id = 1
[[robots]]
name = "b"
marker_id = 2
[[robots]]
name = "c"
marker_id = 3
"""
FRAME_BYTES = 3 * len(COLUMNS) * 8
KILL_AFTER_FRAMES = 150


def test_a_killed_run_leaves_a_readable_log_and_the_report_can_be_rebuilt(tmp_path, capsys):
    """SIGKILL, no chance to close anything: the log has whole frames only, and
    `python -m mitotiani.report` makes the table and the CSV/Parquet exports from it."""
    (tmp_path / "killed.toml").write_text(KILLED)
    out = tmp_path / "results"
    child = subprocess.Popen(
        [sys.executable, "-c", "import sys; from mitotiani.cli.main import main; "
         "sys.exit(main(sys.argv[1:]))", "sim", "--config", str(tmp_path / "killed.toml"),
         "--out", str(out), "--quiet"], stdout=subprocess.DEVNULL,
        stderr=(tmp_path / "stderr.txt").open("w"))
    log = out / "logs" / "killed.bin"
    try:
        while not (log.is_file() and log.stat().st_size > KILL_AFTER_FRAMES * FRAME_BYTES):
            assert child.poll() is None, (tmp_path / "stderr.txt").read_text()
            time.sleep(0.01)
        child.send_signal(signal.SIGKILL)
    finally:
        child.kill()
        child.wait()
    run = read_run(out / "logs", "killed")
    frames = len(run.t)
    assert frames >= KILL_AFTER_FRAMES
    assert 0 <= run.torn_bytes < FRAME_BYTES
    # no torn row: every frame whole, in order, one frame period apart, robots 0..2
    assert np.allclose(np.diff(run.t), 1 / 30)
    assert np.array_equal(run.col("robot"), np.tile([0, 1, 2], (frames, 1)))
    assert np.isfinite(run.col("err")).all()
    assert run.events and run.events[-1]["kind"] != "end"
    assert not (out / "table.md").exists()
    assert report_main([str(out)]) == 0
    assert (out / "table.md").is_file() and (out / "logs" / "killed.parquet").is_file()
    assert len((out / "logs" / "killed.csv").read_text().splitlines()) == 1 + 3 * frames
