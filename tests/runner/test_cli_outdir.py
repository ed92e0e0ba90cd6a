"""The results folder: a folder holding other results is refused (or replaced with
--force), never mixed into; a path that cannot be written is one line naming it and why."""
from __future__ import annotations

import errno

import pytest

from mitotiani.cli.main import main
from mitotiani.runner.log import RunLog

TINY = """
[experiment]
name = "tiny"
duration_s = 5.5
seed = 5
[stages]
converge_s = 5.0
[simulation]
pose_mode = "fast"
[[robots]]
name = "a"
marker_id = 7
[[robots]]
name = "b"
marker_id = 8
[[robots]]
name = "c"
marker_id = 9
"""


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def sim(config, out, *extra) -> int:
    return main(["sim", "--config", str(config), "--out", str(out), "--quiet", *extra])


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if ": error: " in line]
    assert "Traceback" not in err and len(errors) == 1, err
    return errors[0]


def test_a_folder_with_other_results_is_refused_and_left_alone(tmp_path, config, capsys):
    out = tmp_path / "out"
    (out / "logs").mkdir(parents=True)
    (out / "logs" / "old.meta.json").write_text("{}")
    (out / "config.toml").write_text("# another job\n")
    assert sim(config, out) == 2
    line = one_line_error(capsys)
    assert str(out) in line and "--force" in line
    assert (out / "config.toml").read_text() == "# another job\n"
    assert (out / "logs" / "old.meta.json").is_file()


def test_force_replaces_the_old_results_without_mixing(tmp_path, config, capsys):
    out = tmp_path / "out"
    (out / "logs").mkdir(parents=True)
    (out / "logs" / "old.meta.json").write_text("{}")
    (out / "logs" / "old.bin").write_bytes(b"x")
    assert sim(config, out, "--force") == 0
    assert sorted(p.name for p in (out / "logs").iterdir() if p.name.startswith("old")) == []
    assert (out / "config.toml").read_text() == TINY


def test_an_empty_existing_folder_is_used(tmp_path, config):
    out = tmp_path / "out"
    out.mkdir()
    assert sim(config, out) == 0


def test_out_is_a_file(tmp_path, config, capsys):
    out = tmp_path / "out"
    out.write_text("x")
    assert sim(config, out) == 2
    line = one_line_error(capsys)
    assert str(out) in line and "not a folder" in line


def test_out_below_a_file(tmp_path, config, capsys):
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "out"
    assert sim(config, out) == 2
    line = one_line_error(capsys)
    assert str(tmp_path / "file") in line and "not a folder" in line


def test_out_read_only(tmp_path, config, capsys, monkeypatch):
    # as root a chmod does not stop writes: refuse the probe the way a read-only mount does
    from mitotiani.runner import outdir

    def read_only(path):
        raise OSError(errno.EROFS, "Read-only file system", str(path))
    monkeypatch.setattr(outdir, "probe_write", read_only)
    assert sim(config, tmp_path / "out") == 2
    line = one_line_error(capsys)
    assert "Read-only file system" in line and str(tmp_path / "out") in line


def test_disk_full_while_running_is_one_line_naming_the_file(tmp_path, config, capsys,
                                                            monkeypatch):
    def full(self, table):
        raise OSError(errno.ENOSPC, "No space left on device", str(self.records_path))
    monkeypatch.setattr(RunLog, "frame_table", full)
    assert sim(config, tmp_path / "out") == 2
    line = one_line_error(capsys)
    assert "No space left on device" in line and "tiny.bin" in line


def test_the_config_inside_its_own_out_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "X"
    out.mkdir()
    (out / "config.toml").write_text(TINY)
    assert main(["sim", "--config", str(out / "config.toml"), "--out", str(out), "--quiet",
                 "--force"]) == 2
    line = one_line_error(capsys)
    assert "config.toml" in line and "--out" in line
    assert (out / "config.toml").read_text() == TINY


@pytest.fixture
def tiny_disk(tmp_path):
    """A 150 kB tmpfs: a real full disk (needs root and mount; skipped elsewhere)."""
    import subprocess
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=150k", "tmpfs", str(disk)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    yield disk
    subprocess.run(["umount", str(disk)], check=True)


def test_a_really_full_disk_is_one_line_naming_the_folder(tiny_disk, config, capsys):
    assert sim(config, tiny_disk / "out") == 2
    line = one_line_error(capsys)
    assert "No space left on device" in line and str(tiny_disk / "out") in line


def test_run_with_its_config_inside_its_out_folder_is_refused_before_connecting(tmp_path, capsys):
    from test_cli_user_errors import LAB, calibration
    out = tmp_path / "X"
    out.mkdir()
    calibration(out)
    frames = out / "frames"
    frames.mkdir()
    import cv2
    import numpy as np
    cv2.imwrite(str(frames / "0000.png"), np.zeros((720, 1280), np.uint8))
    (out / "config.toml").write_text(LAB.format(source=frames, extra=""))
    assert main(["run", "--config", str(out / "config.toml"), "--out", str(out)]) == 2
    line = one_line_error(capsys)
    assert "holds the config being run" in line
