"""`mitotiani report DIR` rebuilds the table, figures and exports from a results folder's
logs, also after a kill left only the logs; what cannot be reported is one line."""
from __future__ import annotations

import numpy as np

from mitotiani.cli.main import main
from mitotiani.report import ReportError, write_report
from mitotiani.runner.log import RunLog, read_run
from mitotiani.runner.suite import run_meta

from simcases import config
from test_cli_outdir import TINY
from test_cli_user_errors import error_line


def test_report_rebuilds_a_killed_jobs_folder(tmp_path, capsys):
    (tmp_path / "tiny.toml").write_text(TINY)
    out = tmp_path / "out"
    assert main(["sim", "--config", str(tmp_path / "tiny.toml"), "--out", str(out),
                 "--quiet"]) == 0
    # what a kill leaves: the logs as written, no report, the last frame cut
    for name in ("table.md", "table.csv", "trajectories.png", "error_norm.png",
                 "logs/tiny.csv", "logs/tiny.parquet"):
        (out / name).unlink()
    with (out / "logs" / "tiny.bin").open("ab") as f:
        f.write(b"\0" * 100)
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    cap = capsys.readouterr()
    assert "incomplete final frame" in cap.err
    for name in ("table.md", "table.csv", "trajectories.png", "error_norm.png",
                 "logs/tiny.csv", "logs/tiny.parquet"):
        assert (out / name).is_file(), name
    assert "| tiny |" in (out / "table.md").read_text()


def test_report_of_a_folder_without_logs(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    line = error_line(capsys)
    assert str(tmp_path / "logs") in line


def test_report_of_a_missing_folder(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nowhere")]) == 2
    assert "nowhere" in error_line(capsys)


def empty_log(folder, name="test"):
    cfg = config(6.0)
    with RunLog(folder, name) as log:
        log.write_meta(run_meta(cfg, np.zeros((cfg.n, 3)), {"mode": "sim"}))


def test_a_log_with_no_frames_is_left_out_of_the_report(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    empty_log(logs)
    try:
        write_report(tmp_path, [read_run(logs, "test")])
    except ReportError as exc:
        assert "test" in str(exc) and "no frames" in str(exc)
    else:
        raise AssertionError("a report of no frames was written")


def test_report_command_on_logs_with_no_frames(tmp_path, capsys):
    (tmp_path / "logs").mkdir()
    empty_log(tmp_path / "logs")
    assert main(["report", str(tmp_path)]) == 2
    assert "no frames" in error_line(capsys)
