"""SIGTERM and SIGHUP stop a job as Ctrl-C does: every robot stopped, the log closed whole,
the report written for what ran, and the exit code 128 + the signal's number."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from mitotiani.runner.log import COLUMNS, read_run

from test_suite_interrupt import KILLED

FRAME_BYTES = 3 * len(COLUMNS) * 8


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_terminating_signal_stops_the_robots_and_closes_the_log(tmp_path, sig):
    (tmp_path / "job.toml").write_text(KILLED)
    out, err = tmp_path / "results", tmp_path / "stderr.txt"
    child = subprocess.Popen(
        [sys.executable, "-c", "import sys; from mitotiani.cli.main import main; "
         "sys.exit(main(sys.argv[1:]))", "sim", "--config", str(tmp_path / "job.toml"),
         "--out", str(out), "--quiet"], stdout=subprocess.DEVNULL, stderr=err.open("w"))
    log = out / "logs" / "killed.bin"
    try:
        while not (log.is_file() and log.stat().st_size > 60 * FRAME_BYTES):
            assert child.poll() is None, err.read_text()
            time.sleep(0.01)
        child.send_signal(sig)
        assert child.wait(timeout=120) == 128 + sig
    finally:
        child.kill()
        child.wait()
    run = read_run(out / "logs", "killed")
    assert run.torn_bytes == 0
    end = run.events[-1]
    assert end["kind"] == "end" and end["interrupted"]
    stop = [e for e in run.events if e["kind"] == "interrupted"]
    assert stop and sig.name in stop[0]["detail"]
    assert (out / "table.md").is_file()
    assert f"stopped by {sig.name}" in err.read_text().splitlines()[-1]


def test_ctrl_c_is_still_named_ctrl_c_in_the_log(tmp_path):
    from simcases import config, events, run_recorded
    rec = run_recorded(config(6.0), tmp_path, interrupt_at=1.0)
    assert rec.interrupted
    assert events(rec.data, "interrupted")[0]["detail"] == "Ctrl-C: stopping every robot"


def test_a_signal_during_a_frame_waits_for_the_frame_to_end():
    """Raised from the handler, a SIGTERM could land inside compiled code (the simulator's
    numba plant turned it into a SystemError); in a run loop it is raised between frames."""
    from mitotiani.runner import signals

    finished = []
    with signals.stop_on_signals(), signals.deferred():
        os.kill(os.getpid(), signal.SIGTERM)     # as if in the middle of a frame
        finished.append("rest of the frame")     # the frame is not cut short
        with pytest.raises(signals.Stopped) as info:
            signals.raise_pending()
    assert finished == ["rest of the frame"]
    assert info.value.exit_code == 128 + signal.SIGTERM
    signals.raise_pending()                      # taken once: nothing pending any more


def test_a_second_signal_while_one_is_pending_stops_at_once():
    from mitotiani.runner import signals

    with signals.stop_on_signals(), signals.deferred():
        os.kill(os.getpid(), signal.SIGTERM)
        with pytest.raises(signals.Stopped):
            os.kill(os.getpid(), signal.SIGTERM)  # the loop is stuck: do not wait for it
