"""`mitotiani flash`: the avrdude command line, and clear errors for a missing port,
a missing avrdude and a missing image. avrdude 7.1 has no dry-run programmer, so a stub
avrdude on PATH records what the command would have run."""
import os
import stat
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mitotiani.cli.main import main
from mitotiani.firmware import FlashError, avrdude_command, flash


@pytest.fixture
def hex_file(tmp_path):
    p = tmp_path / "fw.hex"
    p.write_text(":00000001FF\n")
    return p


@pytest.fixture
def port(tmp_path):
    p = tmp_path / "ttyUSB9"  # stands in for a device node
    p.write_text("")
    return str(p)


@pytest.fixture
def stub_avrdude(tmp_path, monkeypatch):
    """An avrdude that logs its arguments and succeeds."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    log = tmp_path / "avrdude.args"
    exe = bindir / "avrdude"
    exe.write_text(f"#!{sys.executable}\nimport sys\nopen({str(log)!r}, 'w').write('\\n'.join(sys.argv[1:]))\n")
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{bindir}{os.pathsep}{os.environ['PATH']}")
    return log


def test_command_line_targets_the_bootloader(hex_file):
    cmd = avrdude_command("/dev/ttyUSB0", hex_file)
    assert cmd[:9] == ["avrdude", "-c", "arduino", "-p", "m328p", "-P", "/dev/ttyUSB0", "-b", "115200"]
    assert cmd[-1] == f"flash:w:{hex_file}:i"


def test_flash_runs_avrdude_with_that_command(stub_avrdude, hex_file, port):
    flash(port, hex_file)
    args = stub_avrdude.read_text().splitlines()
    assert args == avrdude_command(port, hex_file)[1:]


def test_missing_port_is_named(hex_file):
    with pytest.raises(FlashError, match=r"/dev/ttyNOPE does not exist"):
        flash("/dev/ttyNOPE", hex_file)


def test_missing_avrdude_says_how_to_install_it(hex_file, port, monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.delenv("AVRDUDE", raising=False)
    with pytest.raises(FlashError, match="avrdude not found.*apt install avrdude"):
        flash(port, hex_file)


def test_missing_image_is_named(tmp_path, port):
    with pytest.raises(FlashError, match="missing.hex does not exist"):
        flash(port, tmp_path / "missing.hex")


def test_cli_dry_run_prints_the_command(hex_file, port, capsys, stub_avrdude):
    assert main(["flash", "--port", port, "--hex", str(hex_file), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "would run:" in out and "-c arduino -p m328p" in out
    assert not stub_avrdude.exists()  # dry run: nothing executed


def test_cli_reports_a_missing_port_as_a_user_error(hex_file, capsys):
    assert main(["flash", "--port", "/dev/ttyNOPE", "--hex", str(hex_file)]) == 2
    assert "/dev/ttyNOPE does not exist" in capsys.readouterr().err


def test_cli_builds_the_image_when_no_hex_is_given(port, capsys, stub_avrdude):
    pytest.importorskip("shutil").which("avr-g++") or pytest.skip("gcc-avr is not installed")
    assert main(["flash", "--port", port, "--robot-id", "3"]) == 0
    args = stub_avrdude.read_text().splitlines()
    written = args[-1].removeprefix("flash:w:").removesuffix(":i")
    assert written.endswith("mitotiani.hex") and os.path.exists(written)


@pytest.fixture
def build_spy(monkeypatch):
    """Records whether the CLI started a build (it must not when flashing cannot work)."""
    import mitotiani.firmware as fw
    calls = []

    def fake_build(**kwargs):
        calls.append(kwargs)
        raise AssertionError("build_avr called")
    monkeypatch.setattr(fw, "build_avr", fake_build)
    return calls


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=st.text(st.characters(whitelist_categories=("Ll", "Lu", "Nd"), whitelist_characters="_-."),
                    min_size=1, max_size=20))
def test_cli_checks_the_port_before_building(name, build_spy, capsys, stub_avrdude, tmp_path):
    missing = tmp_path / "no-such-dir" / name
    assert main(["flash", "--port", str(missing)]) == 2
    err = capsys.readouterr().err
    assert f"{missing} does not exist" in err
    assert build_spy == []


def test_cli_checks_avrdude_before_building(build_spy, port, capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.delenv("AVRDUDE", raising=False)
    assert main(["flash", "--port", port]) == 2
    assert "avrdude not found" in capsys.readouterr().err
    assert build_spy == []


def test_cli_builds_once_port_and_avrdude_are_there(build_spy, port, stub_avrdude):
    with pytest.raises(AssertionError, match="build_avr called"):
        main(["flash", "--port", port, "--robot-id", "2"])
    assert build_spy == [{"baud": None, "robot_id": 2, "check_budget": False}]
