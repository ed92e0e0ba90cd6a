"""`mitotiani sim` end to end on a tiny config: every output file is written and readable."""
from __future__ import annotations

import csv
import json

import cv2
import numpy as np

from mitotiani.cli.main import main
from mitotiani.runner.log import read_run

TINY = """
[experiment]
name = "tiny"
duration_s = 7.0
seed = 5

[controller]
alpha = 0.25
topology = "ring"

[simulation]
pose_mode = "rendered"

[[robots]]
name = "a"
marker_id = 7
[[robots]]
name = "b"
marker_id = 8
[[robots]]
name = "c"
marker_id = 9

[[variants]]
name = "ring"
[[variants]]
name = "solo"
consensus = false
[[variants]]
name = "kick"
perturbations = [{ agent = "b", t0 = 5.5, t1 = 6.0, reference = [0.0, 0.0] }]
"""


def test_sim_command_writes_every_output(tmp_path, capsys):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY)
    out = tmp_path / "results"
    assert main(["sim", "--config", str(cfg), "--out", str(out), "--quiet"]) == 0
    for name in ("config.toml", "versions.json", "table.md", "table.csv", "trajectories.png",
                 "error_norm.png", "perturbation.png", "video.mp4"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for run in ("ring", "solo", "kick"):
        for ext in ("bin", "csv", "parquet", "meta.json", "events.jsonl"):
            assert (out / "logs" / f"{run}.{ext}").is_file()
        data = read_run(out / "logs", run)
        assert data.robots == ["a", "b", "c"]
        assert 7.0 - 0.1 < data.t[-1] <= 7.0 + 1 / 30
    assert (out / "config.toml").read_text() == TINY
    versions = json.loads((out / "versions.json").read_text())
    assert versions["protocol_fingerprint"].startswith("0x") and versions["opencv"] == cv2.__version__
    meta = json.loads((out / "logs" / "solo.meta.json").read_text())
    assert meta["config"]["controller"]["consensus"] is False and meta["seed"] == 5
    rows = list(csv.DictReader((out / "table.csv").open()))
    assert [r["run"] for r in rows] == ["ring", "solo", "kick"]
    assert np.isfinite([float(r["formation_m"]) for r in rows]).all()
    assert "| kick | yes | b |" in (out / "table.md").read_text()
    assert "| ring |" in capsys.readouterr().out
    # the video is the camera view of the first run: 1280x720 frames at half size
    cap = cv2.VideoCapture(str(out / "video.mp4"))
    ok, frame = cap.read()
    assert ok and frame.shape == (360, 640, 3)
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) >= 7 * 30 - 10


def test_sim_command_refuses_a_bad_config_naming_the_key(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(TINY.replace("marker_id = 9", "marker_id = 8"))
    assert main(["sim", "--config", str(cfg), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "robots[2].marker_id" in err and "already used" in err
    assert not (tmp_path / "r").exists()


def test_sim_command_refuses_an_unknown_run(capsys, tmp_path):
    assert main(["sim", "--only", "hexagon", "--out", str(tmp_path / "r")]) == 2
    assert "--only hexagon" in capsys.readouterr().err
