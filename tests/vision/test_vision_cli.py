"""`mitotiani calibrate` end to end on rendered images written to disk."""
import cv2
import numpy as np
import pytest

from mitotiani.cli.main import main
from mitotiani.vision import CameraPose, Intrinsics
from mitotiani.vision.calibration import BoardSpec, FloorMarker
from mitotiani.vision.detect import dictionary_by_name
from mitotiani_sim.camera import Renderer

from vision_world import board_views, floor_mat

BOARD_ARGS = ["--squares", "9x6", "--square-m", "0.08", "--marker-m", "0.06"]


@pytest.fixture(scope="module")
def plain(camera, robot):
    return Renderer(camera, [], robot=robot, seed=9, supersample=2)


def test_calibrate_camera_then_floor(tmp_path, plain, camera, capsys):
    spec = BoardSpec(9, 6, 0.08, 0.06)
    views = tmp_path / "views"
    views.mkdir()
    for k, img in enumerate(board_views(plain, spec, 12, np.random.default_rng(1))):
        cv2.imwrite(str(views / f"view{k:02d}.png"), img)
    cam_yaml = tmp_path / "camera.yaml"
    assert main(["calibrate", "camera", "--images", str(views), "--out", str(cam_yaml), *BOARD_ARGS]) == 0
    intr = Intrinsics.load(cam_yaml)
    np.testing.assert_allclose(intr.K[0, 0], camera.K[0, 0], rtol=0.01)

    markers = [FloorMarker(i, x, y, 0.0, 0.16) for i, (x, y) in
               enumerate([(-1.8, 0.9), (1.8, 0.9), (-1.8, -0.9), (1.8, -0.9), (0.0, 0.0)])]
    cv2.imwrite(str(tmp_path / "floor.png"), floor_mat(plain, markers, dictionary_by_name("DICT_4X4_50")))
    toml = ["dictionary = \"DICT_4X4_50\"", "marker_size_m = 0.16"]
    for m in markers:
        toml += ["[[marker]]", f"id = {m.marker_id}", f"x = {m.x}", f"y = {m.y}"]
    toml += ["[[marker]]", "id = 7", "x = 0.5", "y = 0.5"]  # listed but not on the floor
    (tmp_path / "points.toml").write_text("\n".join(toml) + "\n")
    floor_yaml = tmp_path / "floor.yaml"
    assert main(["calibrate", "floor", "--camera", str(cam_yaml), "--image", str(tmp_path / "floor.png"),
                 "--points", str(tmp_path / "points.toml"), "--out", str(floor_yaml)]) == 0
    assert "markers [7]" in capsys.readouterr().out
    assert np.linalg.norm(CameraPose.load(floor_yaml).position - camera.position) < 0.02


def test_calibrate_board_writes_a_printable_board(tmp_path):
    out = tmp_path / "board.png"
    assert main(["calibrate", "board", "--out", str(out), "--px-per-square", "50"]) == 0
    img = cv2.imread(str(out), cv2.IMREAD_GRAYSCALE)
    assert img.shape == (5 * 50 + 50, 7 * 50 + 50)


def test_calibrate_reports_user_errors(tmp_path, capsys):
    assert main(["calibrate", "camera", "--images", str(tmp_path / "none"), "--out", str(tmp_path / "c.yaml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["calibrate", "floor", "--camera", str(tmp_path / "c.yaml"), "--image", "x.png",
                 "--points", "p.toml", "--out", str(tmp_path / "f.yaml")]) == 2
    assert "camera intrinsics file" in capsys.readouterr().err
