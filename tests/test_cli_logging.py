"""The command line's diagnostics go through logging, and still reach the terminal."""
import logging

import pytest

from mitotiani.cli.main import main
from mitotiani.runner.suite import _Teller


def test_a_command_error_is_logged_and_printed_on_one_line(caplog, capsys, tmp_path):
    missing = tmp_path / "nowhere.toml"
    with caplog.at_level(logging.INFO, logger="mitotiani"):
        assert main(["run", "--config", str(missing), "--out", str(tmp_path / "out")]) == 2
    errors = [r for r in caplog.records if r.levelno == logging.ERROR and r.name == "mitotiani"]
    assert len(errors) == 1 and "mitotiani run: error:" in errors[0].getMessage()
    err = capsys.readouterr().err
    assert err.count("mitotiani run: error:") == 1 and "Traceback" not in err


def test_verbose_lets_debug_messages_through(capsys):
    with pytest.raises(SystemExit):
        main(["-v", "--version"])             # argparse exits before logging is set up
    assert main(["-v"]) == 2                  # help, and the logger now at debug
    logging.getLogger("mitotiani.test").debug("a debug line")
    assert "a debug line" in capsys.readouterr().err
    main([])                                  # without -v: back to info
    logging.getLogger("mitotiani.test").debug("hidden")
    assert "hidden" not in capsys.readouterr().err


def test_notable_run_events_are_logged_under_mitotiani_events(caplog):
    tell = _Teller()
    with caplog.at_level(logging.INFO, logger="mitotiani.events"):
        tell({"t": 1.5, "kind": "marker_lost", "robot": "r2", "detail": "commanded to stop"})
        tell({"t": 1.6, "kind": "link_ready", "robot": "r3"})          # not lost before: quiet
    (record,) = caplog.records
    assert record.name == "mitotiani.events" and record.levelno == logging.WARNING
    assert "t = 1.50 s r2: marker_lost commanded to stop" in record.getMessage()
