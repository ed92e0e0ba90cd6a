"""Ctrl-C in the middle of a job: the run under way stops, its log is complete, and the
report covers the runs that did run."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from mitotiani.runner.config import parse_config
from mitotiani.runner.log import read_run
from mitotiani.runner.suite import run_suite
from mitotiani_sim.session import open_sim_session

from simcases import PAPER


def test_ctrl_c_in_the_second_run_reports_both(tmp_path):
    d = copy.deepcopy(PAPER)
    d["experiment"]["duration_s"] = 7.0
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
