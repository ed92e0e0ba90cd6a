"""`mitotiani run` refuses, before anything moves, configs that cannot drive real robots."""
from __future__ import annotations

from pathlib import Path

from mitotiani.cli.main import main

EXAMPLE = Path(__file__).resolve().parents[2] / "configs" / "lab_example.toml"

LAB = """
[camera]
source = "{camera}"
floor = "{floor}"

[[robots]]
name = "a"
port = "{port}"
marker_id = 1
"""


def _write(tmp_path, **kw):
    floor = tmp_path / "floor.yaml"
    floor.write_text("%YAML:1.0\\n")
    values = {"camera": str(floor), "floor": str(floor), "port": "/dev/rfcomm-none"} | kw
    cfg = tmp_path / "lab.toml"
    cfg.write_text(LAB.format(**values))
    return cfg


def test_run_refuses_a_port_that_does_not_exist(tmp_path, capsys):
    cfg = _write(tmp_path)
    assert main(["run", "--config", str(cfg), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "robots[0].port" in err and "/dev/rfcomm-none does not exist" in err


def test_run_refuses_simulated_ports(tmp_path, capsys):
    cfg = _write(tmp_path, port="sim://a")
    assert main(["run", "--config", str(cfg)]) == 2
    assert "robots[0].port" in capsys.readouterr().err


def test_run_refuses_the_simulated_camera(tmp_path, capsys):
    cfg = _write(tmp_path, camera="sim", port="socket://127.0.0.1:9")
    assert main(["run", "--config", str(cfg)]) == 2
    assert "camera.source" in capsys.readouterr().err


def test_example_lab_config_parses_and_names_its_missing_port(capsys):
    assert main(["run", "--config", str(EXAMPLE)]) == 2
    assert "robots[0].port: port /dev/rfcomm0 does not exist" in capsys.readouterr().err
