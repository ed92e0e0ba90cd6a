"""A run's log files are the same bytes whichever executor ran it."""
from __future__ import annotations

import copy

import pytest

from mitotiani.runner.config import parse_config, read_toml
from mitotiani.runner.executor import DaskCluster, ExecutorError, InProcess, LocalPool, \
    make_executor
from mitotiani.runner.suite import run_suite
from mitotiani_sim.session import open_sim_session

PAPER, _, _ = read_toml(None)


def tiny_suite():
    d = copy.deepcopy(PAPER)
    d["experiment"].update(duration_s=2.0, seed=4, seeds=1)
    d["stages"]["converge_s"] = 1.0
    d["simulation"]["pose_mode"] = "fast"
    d["variants"] = [{"name": "full"}, {"name": "ring", "topology": "ring"},
                     {"name": "kick", "perturbations": [
                         {"agent": 2, "t0": 1.2, "t1": 1.5, "reference": [0.0, 0.0]}]}]
    return parse_config(d, "tiny.toml")


def log_bytes(out):
    return {p.name: p.read_bytes() for p in sorted((out / "logs").iterdir())}


def test_logs_are_byte_identical_in_process_on_a_pool_and_on_dask(tmp_path, local_cluster):
    cfg = tiny_suite()
    logs = {}
    for name, executor in (("in_process", InProcess()), ("pool", LocalPool(2)),
                           ("dask", DaskCluster(local_cluster))):
        with executor:
            suite = run_suite(cfg, open_sim_session, tmp_path / name, executor=executor,
                              show_progress=False)
        assert [r.name for r in suite.results] == ["full", "ring", "kick"]
        logs[name] = log_bytes(tmp_path / name)
        assert (tmp_path / name / "table.csv").read_text() == \
            (tmp_path / "in_process" / "table.csv").read_text()
    # every run's log, meta and events, and the report's CSV/Parquet exports of its log
    assert {name.split(".", 1)[0] for name in logs["in_process"]} == {"full", "ring", "kick"}
    assert len(logs["in_process"]) == 3 * 5
    assert logs["pool"] == logs["in_process"]
    assert logs["dask"] == logs["in_process"]


def test_a_failing_run_stops_the_job_with_its_error(tmp_path):
    d = copy.deepcopy(PAPER)
    d["experiment"].update(duration_s=2.0, seeds=1)
    d["stages"]["converge_s"] = 1.0
    d["simulation"].update(pose_mode="fast", link={"drop_prob": 1.0})   # nobody answers
    d["variants"] = [{"name": "a"}, {"name": "b"}]
    with LocalPool(2) as pool, pytest.raises(Exception, match="did not answer hello"):
        run_suite(parse_config(d, "dead.toml"), open_sim_session, tmp_path, executor=pool,
                  show_progress=False)


def test_executor_choice():
    assert isinstance(make_executor(jobs=1), InProcess)
    assert isinstance(make_executor(jobs=None, runs=1), InProcess)
    with make_executor(jobs=2) as pool:
        assert isinstance(pool, LocalPool) and pool.parallel
    with pytest.raises(ExecutorError, match="--jobs"):
        make_executor(jobs=0)


def test_a_missing_dask_names_the_extra_to_install(monkeypatch):
    import builtins
    real_import = builtins.__import__

    def no_distributed(name, *args, **kwargs):
        if name == "distributed":
            raise ImportError("No module named 'distributed'")
        return real_import(name, *args, **kwargs)
    monkeypatch.setattr(builtins, "__import__", no_distributed)
    with pytest.raises(ExecutorError, match=r"mitotiani\[cluster\]"):
        DaskCluster("tcp://127.0.0.1:1")
