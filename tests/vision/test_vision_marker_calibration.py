"""`mitotiani calibrate markers` in simulation: a toleranced fleet, rendered frames and the
real localizer. The command recovers each robot's drawn marker placement, a run that reads
the written file localizes the axles better than one without, and the drive stops every
robot on Ctrl-C and on a robot with no room to drive."""
from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mitotiani.cli.main import main
from mitotiani.config import parse_config
from mitotiani.robot import load_robot
from mitotiani.runner.checks import check_config
from mitotiani.runner.marker_drive import DriveSettings, MarkerDrive, MarkerDriveError, free_run
from mitotiani_sim.fleet import draw_fleet
from mitotiani_sim.session import open_sim_session

SEED = 5
CONFIG = f"""
[experiment]
name = "calib"
seed = {SEED}

[camera]
source = "sim"
{{markers}}

[simulation]
pose_mode = "rendered"
fleet = "toleranced"

[formation]
kind = "paper_circle"
center_amplitude_m = 0.7
center_rate_rad_s = 0.2
radius_m = 0.3
rotation_rate_rad_s = 0.6

[[robots]]
name = "r1"
marker_id = 1

[[robots]]
name = "r2"
marker_id = 2
"""
# What the issue asks of the calibration in simulation.
OFFSET_BOUND_M, ROTATION_BOUND_DEG = 0.001, 0.5


def _write(folder: Path, markers: str = "") -> Path:
    path = folder / "lab.toml"
    path.write_text(CONFIG.replace("{markers}", markers))
    return path


def _load(path: Path):
    data = tomllib.loads(path.read_text())
    cfg = parse_config(data, str(path), path.parent)
    check_config(cfg)
    return cfg


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    folder = tmp_path_factory.mktemp("calib")
    assert main(["calibrate", "markers", "--config", str(_write(folder))]) == 0
    return folder / "markers.toml"


def test_calibration_recovers_the_drawn_marker_placements(calibrated):
    builds = draw_fleet(load_robot(), 2, SEED)       # what the session's fleet drew
    written = tomllib.loads(calibrated.read_text())["robots"]
    assert [r["name"] for r in written] == ["r1", "r2"] and [r["marker_id"] for r in written] == [1, 2]
    for entry, build in zip(written, builds):
        m = build.marker
        assert math.hypot(m.dx_m, m.dy_m) > 5e-4                 # there was something to find
        assert math.hypot(entry["dx_m"] - m.dx_m, entry["dy_m"] - m.dy_m) < OFFSET_BOUND_M
        assert abs(entry["rotation_deg"] - math.degrees(m.rotation_rad)) < ROTATION_BOUND_DEG


def _axle_error(cfg) -> float:
    """Mean distance of the localizer's poses from the true axle centres while the robots
    drive arcs (so the heading turns the marker's offset around)."""
    cfg = dataclasses.replace(cfg, camera=dataclasses.replace(cfg.camera, latency_s=0.0))
    session = open_sim_session(cfg, np.array([[-0.5, 0.2, 0.3], [0.6, -0.3, 2.0]]))
    errors = []
    try:
        for k in range(45):
            frame = session.source.read()
            poses, seen = session.observe(frame.timestamp_s, frame)
            truth = session.sim.poses()        # no latency: the world as the frame shows it
            session.links.poll()
            session.links.send_wheel_speeds(np.array([[2.0, 6.0], [6.0, 2.0]]))
            if k >= 10 and seen.all():
                errors.append(np.hypot(*(poses[:, :2] - truth[:, :2]).T))
    finally:
        session.links.stop_all()
        session.after_stop()
        session.close()
    assert len(errors) > 25
    return float(np.mean(errors))


def test_a_run_with_the_file_localizes_the_axles_better(calibrated):
    folder = calibrated.parent
    without = _axle_error(_load(_write(folder)))
    with_file = _axle_error(_load(_write(folder, 'markers = "markers.toml"')))
    assert with_file < 0.5 * without, (with_file, without)
    assert with_file < 5e-4


class _Interrupting:
    """A frame source that raises KeyboardInterrupt (Ctrl-C) at its k-th read."""

    def __init__(self, source, k: int):
        self.source, self.k = source, k

    def read(self):
        self.k -= 1
        if self.k < 0:
            raise KeyboardInterrupt
        return self.source.read()


def _session(tmp_path, starts, **simulation):
    cfg = _load(_write(tmp_path))
    cfg = dataclasses.replace(cfg, simulation=dataclasses.replace(cfg.simulation, pose_mode="fast",
                                                                  **simulation))
    return cfg, open_sim_session(cfg, np.asarray(starts, float))


def test_ctrl_c_mid_spin_stops_every_robot(tmp_path):
    cfg, session = _session(tmp_path, [[-0.5, 0.2, 0.3], [0.6, -0.3, 2.0]])
    try:
        session.source = _Interrupting(session.source, 40)   # ~1.3 s: robot 1 is spinning
        with pytest.raises(KeyboardInterrupt):
            MarkerDrive(cfg, session).run()
        assert np.abs(session.sim.wheel_speeds()).max() < 0.05
    finally:
        session.close()


def test_a_robot_without_room_for_its_line_is_stopped_and_named(tmp_path):
    cfg, session = _session(tmp_path, [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]])
    # A 0.4 m square around r1: 0.14 m from its body to every wall, short of the line.
    cfg = dataclasses.replace(cfg, workspace=dataclasses.replace(cfg.workspace, width_m=0.4,
                                                                 height_m=0.4))
    try:
        with pytest.raises(MarkerDriveError, match=r"r1 has no room for a 0.2 m line from "
                                                   r"\(-?0.00, -?0.00\) m in any direction"):
            MarkerDrive(cfg, session, DriveSettings(turns=1.0)).run()
        assert np.abs(session.sim.wheel_speeds()).max() < 0.05
    finally:
        session.close()


def test_free_run_stops_at_the_walls_and_at_other_robots():
    half, r = (2.0, 1.0), 0.1
    angles = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])
    np.testing.assert_allclose(free_run(np.array([0.0, 0.0]), angles, half, r, np.zeros((0, 2))),
                               [1.9, 0.9, 1.9, 0.9])
    run = free_run(np.array([0.0, 0.0]), angles, half, r, np.array([[0.5, 0.0]]))
    np.testing.assert_allclose(run, [0.3, 0.9, 1.9, 0.9])        # touches at 2 r
    # Already touching: only directions away from it are free.
    run = free_run(np.array([0.0, 0.0]), angles, half, r, np.array([[0.15, 0.0]]))
    assert run[0] == 0 and run[2] == pytest.approx(1.9)


def test_a_robot_out_of_view_is_named_before_anything_moves(tmp_path):
    text = CONFIG.replace("{markers}", "").replace('pose_mode = "rendered"', 'pose_mode = "fast"')
    text += '\n[[simulation.faults]]\nkind = "occlude"\nagent = "r2"\nt0 = 0.0\nt1 = 50.0\n'
    (tmp_path / "lab.toml").write_text(text)
    cfg = _load(tmp_path / "lab.toml")
    starts = np.array([[-0.5, 0.2, 0.3], [0.6, -0.3, 2.0]])
    session = open_sim_session(cfg, starts)
    try:
        with pytest.raises(MarkerDriveError, match="does not see the marker of r2: put every robot"):
            MarkerDrive(cfg, session).run()
        np.testing.assert_allclose(session.sim.poses(), starts, atol=1e-6)
    finally:
        session.close()


def _cli(tmp_path: Path, caplog, text: str) -> tuple[int, str]:
    (tmp_path / "lab.toml").write_text(text)
    code = main(["calibrate", "markers", "--config", str(tmp_path / "lab.toml")])
    return code, caplog.records[-1].getMessage() if caplog.records else ""


def test_the_command_refuses_a_recording(tmp_path, caplog):
    text = CONFIG.replace("{markers}", "").replace('source = "sim"', 'source = "run.mp4"')
    code, error = _cli(tmp_path, caplog, text)
    assert code == 2 and "camera.source: 'run.mp4' is a recording" in error


def test_the_command_needs_no_marker_file_and_writes_none_when_it_fails(tmp_path, caplog):
    """The config names a markers.toml that does not exist yet (the first calibration);
    r1 is out of view, so the drive stops before anything moves and writes nothing."""
    text = CONFIG.replace("{markers}", 'markers = "markers.toml"').replace(
        'pose_mode = "rendered"', 'pose_mode = "fast"')
    text += '\n[[simulation.faults]]\nkind = "occlude"\nagent = "r1"\nt0 = 0.0\nt1 = 50.0\n'
    code, error = _cli(tmp_path, caplog, text)
    assert code == 2 and "does not see the marker of r1" in error and "every robot was stopped" in error
    assert not (tmp_path / "markers.toml").exists()
