"""Sweeps run: the same table on a local pool and on a Dask cluster, after a resume as
after one go, with a failing run recorded while the others finish."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from mitotiani.cli.main import main
from mitotiani.report.table import error_row
from mitotiani.runner.executor import DaskCluster, Executor, InProcess, LocalPool
from mitotiani.runner.log import read_run
from mitotiani.sweep.plot import plot_metric, t_interval
from mitotiani.sweep.results import read_table
from mitotiani.sweep.run import run_sweep
from mitotiani.sweep.spec import read_sweep
from mitotiani_sim.session import open_sim_session

from sweepcases import sweep_file

AXES = 'controller.alpha = [0.5, 1.0]\ncontroller.topology = ["full", "ring"]\n'


def sweep(tmp_path, seeds: int, out, executor: Executor):
    spec = read_sweep(sweep_file(tmp_path, AXES + f"seeds = {seeds}\n",
                                 name=f"seeds{seeds}.toml"))
    with executor:
        return run_sweep(spec, open_sim_session, out, executor=executor, show_progress=False)


@pytest.fixture(scope="module")
def pooled(tmp_path_factory):
    """The whole sweep in one go on two local processes."""
    tmp = tmp_path_factory.mktemp("pooled")
    return sweep(tmp, 2, tmp / "out", LocalPool(2))


def test_a_sweep_writes_one_row_per_run_with_the_reports_metrics(pooled):
    table = read_table(pooled.out)
    assert len(table) == 8 and (table["status"] == "done").all()
    assert list(table.columns[:6]) == ["key", "status", "error", "controller.alpha",
                                       "controller.topology", "seed"]
    assert table["key"].is_unique
    csv = pd.read_csv(pooled.out / "results.csv", dtype={"error": "str"})
    csv = csv.fillna({"error": ""})                    # CSV tells no empty text from none
    pd.testing.assert_frame_equal(csv, table, check_dtype=False)
    first = table.iloc[0]
    row = error_row(read_run(pooled.out / "runs" / first["key"], first["run"]))
    assert first["formation_m"] == row.formation and first["agent_2_m"] == row.per_agent[1]
    assert first["topology"] == first["controller.topology"] == row.topology


def test_a_dask_cluster_gives_the_same_table_as_the_local_pool(tmp_path, pooled, local_cluster):
    on_dask = sweep(tmp_path, 2, tmp_path / "out", DaskCluster(local_cluster))
    pd.testing.assert_frame_equal(read_table(on_dask.out), read_table(pooled.out))
    key = on_dask.table["key"][3]
    for name in ("paper.bin", "paper.events.jsonl", "paper.meta.json"):
        assert (on_dask.out / "runs" / key / name).read_bytes() == \
            (pooled.out / "runs" / key / name).read_bytes()


def test_a_resumed_sweep_runs_only_the_rest_and_gives_the_same_table(tmp_path, pooled):
    out = tmp_path / "out"
    first = sweep(tmp_path, 1, out, InProcess())        # the first seed of every cell
    assert (first.ran, first.skipped) == (4, 0)
    rest = sweep(tmp_path, 2, out, LocalPool(2))
    assert (rest.ran, rest.skipped) == (4, 4)
    pd.testing.assert_frame_equal(read_table(out), read_table(pooled.out))
    again = sweep(tmp_path, 2, out, InProcess())
    assert (again.ran, again.skipped) == (0, 8)


class _KilledAfter(Executor):
    """In process, then Ctrl-C after `runs` runs have finished: a sweep cut short."""

    def __init__(self, runs: int):
        self.runs = runs

    def outcomes(self, fn, items):
        for k, outcome in enumerate(InProcess().outcomes(fn, items)):
            if k == self.runs:
                raise KeyboardInterrupt
            yield outcome


def test_an_interrupted_sweep_resumes_to_the_same_table(tmp_path, pooled):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        sweep(tmp_path, 2, out, _KilledAfter(3))
    partial = read_table(out)
    assert list(partial["status"]).count("done") == 3
    assert list(partial["status"]).count("not run") == 5
    resumed = sweep(tmp_path, 2, out, LocalPool(2))
    assert (resumed.ran, resumed.skipped) == (5, 3)
    pd.testing.assert_frame_equal(read_table(out), read_table(pooled.out))


def test_a_failing_run_is_recorded_and_the_others_finish(tmp_path):
    # drop_prob = 1: no robot ever answers, so that run fails as it connects
    spec = read_sweep(sweep_file(tmp_path, "simulation.link.drop_prob = [0.0, 1.0]\n"
                                           "seeds = 2\n"))
    result = run_sweep(spec, open_sim_session, tmp_path / "out", executor=InProcess(),
                       show_progress=False)
    table = read_table(tmp_path / "out")
    assert list(table["status"]) == ["done", "done", "failed", "failed"]
    assert "FleetError" in table["error"][2] and table["error"][0] == ""
    assert np.isfinite(table["formation_m"][:2]).all() and table["formation_m"][2:].isna().all()
    failures = [json.loads(line) for line in (tmp_path / "out" / "failures.jsonl").open()]
    assert [f["key"] for f in failures] == list(table["key"][2:]) == \
        [f["key"] for f in result.failures]
    assert "did not answer hello" in failures[0]["detail"]


def test_fleet_sizes_in_one_table(tmp_path):
    spec = read_sweep(sweep_file(tmp_path, "fleet_size = [2, 3]\n"))
    table = run_sweep(spec, open_sim_session, tmp_path / "out", executor=InProcess(),
                      show_progress=False).table
    assert list(table["robots"]) == list(table["fleet_size"]) == [2, 3]
    assert np.isnan(table["agent_3_m"][0]) and np.isfinite(table["agent_3_m"][1])


def test_the_sweep_command_runs_resumes_and_plots(tmp_path, capsys):
    spec_path = sweep_file(tmp_path, 'controller.alpha = [0.5, 1.0]\nseeds = 2\n')
    out = tmp_path / "out"
    args = ["sweep", "--config", str(spec_path), "--out", str(out), "--quiet"]
    assert main(args + ["--jobs", "2"]) == 0
    assert main(args + ["--jobs", "1", "--plot", "controller.alpha"]) == 0
    assert "0 run(s) run, 4 already finished, 0 failed" in capsys.readouterr().err
    plot = out / "plot_formation_m_vs_controller_alpha.png"
    assert plot.stat().st_size > 0 and (out / "sweep.toml").read_text() == spec_path.read_text()
    assert main(args + ["--plot", "controller.beta"]) == 2
    assert "controller.beta" in capsys.readouterr().err


def test_the_sweep_command_runs_on_a_named_dask_scheduler(tmp_path, local_cluster, pooled):
    spec_path = sweep_file(tmp_path, AXES + "seeds = 2\n")
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(spec_path), "--out", str(out), "--quiet",
                 "--cluster", local_cluster.scheduler_address]) == 0
    pd.testing.assert_frame_equal(read_table(out), read_table(pooled.out))


def test_plots_one_line_per_topology_with_t_interval_bands(tmp_path, pooled):
    path = plot_metric(pooled.table, "controller.alpha", tmp_path / "p.png")
    assert path.stat().st_size > 0
    mean, low, high = t_interval(np.array([1.0, 2.0, 3.0]))
    # t(0.975, 2) = 4.303, standard error 1/sqrt(3)
    assert mean == 2.0 and high - mean == pytest.approx(4.3027 / np.sqrt(3), rel=1e-4)
    assert low == pytest.approx(2 * mean - high)
