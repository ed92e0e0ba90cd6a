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


# The CI-sized job over seeds: two seeds of every variant in fast mode, seed 5 rendered too.
def test_a_job_over_two_seeds_writes_the_statistics_and_every_output(tmp_path, capsys):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY)
    out = tmp_path / "results"
    assert main(["sim", "--config", str(cfg), "--out", str(out), "--quiet", "--seeds", "2"]) == 0
    for name in ("table.md", "table.csv", "table_seeds.csv", "table_paired.csv",
                 "table_twins.csv", "trajectories.png", "error_norm.png", "perturbation.png",
                 "video.mp4"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    runs = [f"{v}_seed{s}" for v in ("ring", "solo", "kick") for s in (5, 6)] + \
        [f"{v}_seed5_rendered" for v in ("ring", "solo", "kick")]
    for run in runs:
        for ext in ("bin", "csv", "parquet", "meta.json", "events.jsonl"):
            assert (out / "logs" / f"{run}.{ext}").is_file(), (run, ext)
    meta = json.loads((out / "logs" / "solo_seed6.meta.json").read_text())
    assert (meta["variant"], meta["seed"], meta["sample"]) == ("solo", 6, True)
    assert meta["mode"]["pose_mode"] == "fast"
    twin = json.loads((out / "logs" / "solo_seed5_rendered.meta.json").read_text())
    assert (twin["variant"], twin["seed"], twin["sample"]) == ("solo", 5, False)
    assert twin["mode"]["pose_mode"] == "rendered"
    # a seed draws the same starts and fleet in every variant and either pose mode
    for other in ("solo_seed5", "ring_seed5", "kick_seed5"):
        same = json.loads((out / "logs" / f"{other}.meta.json").read_text())
        assert same["starts"] == twin["starts"] and same["mode"]["builds"] == twin["mode"]["builds"]
    assert meta["starts"] != twin["starts"]

    summary = list(csv.DictReader((out / "table_seeds.csv").open()))
    formation = {r["variant"]: r for r in summary if r["metric"] == "formation_m"}
    assert set(formation) == {"ring", "solo", "kick"}
    for r in formation.values():
        assert r["seeds"] == "2" and float(r["low"]) <= float(r["mean"]) <= float(r["high"])
    theory = {r["variant"]: float(r["mean"]) for r in summary if r["metric"] == "theory_steady_m"}
    assert np.isfinite(theory["ring"]) and np.isfinite(theory["solo"])
    assert np.isnan(theory["kick"])                      # a perturbed run has no steady law
    paired = list(csv.DictReader((out / "table_paired.csv").open()))
    assert {(r["a"], r["b"]) for r in paired} == {("ring", "solo")}
    assert all(r["seeds"] == "2" and 0 <= float(r["t_test_p"]) <= 1 for r in paired)
    twins = list(csv.DictReader((out / "table_twins.csv").open()))
    assert sorted(r["variant"] for r in twins) == ["kick", "ring", "solo"]
    rows = list(csv.DictReader((out / "table.csv").open()))
    assert sorted(r["run"] for r in rows) == sorted(runs)
    md = (out / "table.md").read_text()
    for heading in ("Over 2 seeds: mean ± 95 % CI", "Paired differences", "fast twins",
                    "Perturbation runs over seeds", "# Per run"):
        assert heading in md, heading
    assert "| ring | solo | formation | 2 |" in md
    # the video is the first variant's rendered run: the camera view, not the top-down one
    cap = cv2.VideoCapture(str(out / "video.mp4"))
    ok, frame = cap.read()
    assert ok and frame.shape == (360, 640, 3)
    assert "9 run(s)" in capsys.readouterr().err          # 3 variants x 2 seeds + 3 rendered


def test_sim_command_refuses_a_bad_seed_count_naming_the_key(capsys, tmp_path):
    for bad in ("0", "1001"):
        assert main(["sim", "--seeds", bad, "--out", str(tmp_path / "r")]) == 2
        assert "experiment.seeds" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
