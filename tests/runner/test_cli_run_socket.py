"""`mitotiani run` through its real-robot path: threaded links to socket:// ports (the
simulator's TCP bridge, in real time), frames from a folder of camera images, calibration
files on disk. The frames are a still of the robots, so this checks the plumbing: every
robot connects, is seen where it stands and is sent setpoints, and the outputs are written."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from mitotiani.cli.main import main
from mitotiani.robot import load_robot
from mitotiani.runner.log import read_run
from mitotiani.vision import CameraPose, Intrinsics

POSES = np.array([[-0.8, 0.4, 0.3], [0.6, 0.5, -1.2], [0.5, -0.6, 2.0], [-0.7, -0.5, -2.8]])


@pytest.fixture
def bridge():
    from mitotiani_sim.bridge import SocketBridge
    from mitotiani_sim.world import World
    world = World(POSES, names=[f"r{i + 1}" for i in range(4)], robot_ids=[1, 2, 3, 4],
                  realtime=True)
    br = SocketBridge(world, base_port=0).start()
    yield br
    br.stop()
    world.close()


def test_run_command_on_socket_robots_and_an_image_folder(tmp_path, bridge, capsys):
    from mitotiani_sim.camera import CameraModel, Renderer
    camera = CameraModel.from_config()
    renderer = Renderer(camera, [1, 2, 3, 4], seed=1)
    frames = tmp_path / "frames"
    frames.mkdir()
    for k in range(45):
        cv2.imwrite(str(frames / f"{k:04d}.png"), renderer.render(POSES, [1, 2, 3, 4]))
    Intrinsics(camera.K, camera.dist, camera.width, camera.height).save(tmp_path / "camera.yaml")
    CameraPose(camera.rvec, camera.t).save(tmp_path / "floor.yaml")
    robots = "".join(f'[[robots]]\nname = "r{i + 1}"\nport = "{url}"\nmarker_id = {i + 1}\n\n'
                     for i, url in enumerate(bridge.urls()))
    cfg = tmp_path / "lab.toml"
    cfg.write_text(f"""
[experiment]
name = "socket"
duration_s = 1.4
[stages]
converge_s = 0.5
[camera]
source = "{frames}"
intrinsics = "camera.yaml"
floor = "floor.yaml"

{robots}""")
    out = tmp_path / "out"
    assert main(["run", "--config", str(cfg), "--out", str(out), "--quiet"]) == 0
    for name in ("table.md", "table.csv", "trajectories.png", "error_norm.png", "video.mp4",
                 "logs/socket.csv", "logs/socket.meta.json", "logs/socket.events.jsonl"):
        assert (out / name).is_file(), name
    run = read_run(out / "logs", "socket")
    assert run.meta["mode"]["mode"] == "real"
    assert len(run.t) >= 40
    assert np.all(run.col("seen")[2:] == 1)
    # seen where it stands: the control point of the rendered pose
    ell = load_robot().geometry.control_point_m
    p = POSES[:, :2] + ell * np.column_stack([np.cos(POSES[:, 2]), np.sin(POSES[:, 2])])
    assert np.abs(run.measured[-1] - p).max() < 0.01
    assert np.all(run.col("link_ok")[-1] == 1)
    assert np.all(run.col("setpoints_sent")[-1] >= 30)
    assert np.any(np.abs(run.col("wl_cmd")[-1]) > 0)
