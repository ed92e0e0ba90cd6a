"""User errors that used to end in a traceback (or, worse, exit 0): each is now one line
naming the key or option, the value and what is valid, with exit code 2."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import mitotiani.firmware as fw
from mitotiani.cli.main import main
from mitotiani.links.hc05_checks import HC05_BAUDS
from mitotiani.vision import CameraPose, Intrinsics

from test_cli_outdir import TINY


def error_line(capsys) -> str:
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if ": error: " in line]
    assert "Traceback" not in err and len(errors) == 1, err
    return errors[0]


def sim(tmp_path, text: str | bytes, *extra) -> int:
    cfg = tmp_path / "c.toml"
    cfg.write_bytes(text if isinstance(text, bytes) else text.encode())
    return main(["sim", "--config", str(cfg), "--out", str(tmp_path / "out"), "--quiet", *extra])


def _is_utf8(b: bytes) -> bool:
    try:
        b.decode("utf-8")
        return True
    except UnicodeDecodeError:
        return False


@settings(max_examples=15, deadline=None)
@given(junk=st.binary(min_size=1, max_size=8).filter(lambda b: not _is_utf8(b)))
def test_any_config_that_is_not_utf8_is_refused(tmp_path_factory, junk):
    assert sim(tmp_path_factory.mktemp("enc"), junk + TINY.encode()) == 2


def test_a_config_that_is_not_utf8_says_so(tmp_path, capsys):
    assert sim(tmp_path, b"\xff\xfe" + TINY.encode()) == 2
    line = error_line(capsys)
    assert "c.toml" in line and "UTF-8" in line and "byte 0xff" in line


@pytest.mark.parametrize("name", ["a\\u0000b", "\\u0000"])
def test_a_nul_in_a_variant_name_is_named(tmp_path, capsys, name):
    assert sim(tmp_path, TINY + f'[[variants]]\nname = "{name}"\n') == 2
    line = error_line(capsys)
    assert "variants[0].name" in line and "NUL" in line


@pytest.mark.parametrize("width", ["0", "-1"])
def test_camera_width_zero_or_negative(tmp_path, capsys, width):
    assert sim(tmp_path, TINY + f"[camera]\nwidth = {width}\n") == 2
    assert "camera.width" in error_line(capsys)


def test_camera_fps_below_the_loop(tmp_path, capsys):
    assert sim(tmp_path, TINY + "[camera]\nfps = 0.01\n") == 2
    assert "camera.fps" in error_line(capsys)


@pytest.mark.parametrize("listen", ["nan", "inf", "-1"])
def test_robots_listen_must_be_a_finite_time(capsys, listen):
    assert main(["robots", "--port", "sim://a", "--simulate", "--listen", listen]) == 2
    line = error_line(capsys)
    assert "--listen" in line and listen in line


@pytest.mark.parametrize("px", ["0", "-3"])
def test_calibrate_board_needs_a_positive_square(tmp_path, capsys, px):
    assert main(["calibrate", "board", "--px-per-square", px, "--out",
                 str(tmp_path / "b.png")]) == 2
    assert "--px-per-square" in error_line(capsys)
    assert not (tmp_path / "b.png").exists()


@pytest.mark.parametrize("baud", ["0", "-5", "12345"])
def test_flash_refuses_a_baud_the_radio_cannot_run_before_building(tmp_path, capsys, monkeypatch,
                                                                 baud):
    built = []
    monkeypatch.setattr(fw, "build_avr", lambda **kw: built.append(kw))
    port = tmp_path / "ttyUSB0"
    port.write_text("")
    assert main(["flash", "--port", str(port), "--baud", baud, "--dry-run"]) == 2
    line = error_line(capsys)
    assert "--baud" in line and baud in line and "38400" in line
    assert built == []


def calibration(tmp_path, width=1280, height=720):
    from mitotiani_sim.camera import CameraModel
    camera = CameraModel.from_config()
    Intrinsics(camera.K, camera.dist, width, height).save(tmp_path / "camera.yaml")
    CameraPose(camera.rvec, camera.t).save(tmp_path / "floor.yaml")


LAB = """
[camera]
source = "{source}"
intrinsics = "camera.yaml"
floor = "floor.yaml"
{extra}
[[robots]]
name = "a"
port = "socket://127.0.0.1:9"
marker_id = 1
"""


def run(tmp_path, source, extra="") -> int:
    cfg = tmp_path / "lab.toml"
    cfg.write_text(LAB.format(source=source, extra=extra))
    return main(["run", "--config", str(cfg), "--out", str(tmp_path / "out"), "--quiet"])


def test_run_refuses_an_empty_video_file_before_connecting(tmp_path, capsys):
    calibration(tmp_path)
    (tmp_path / "empty.mp4").write_bytes(b"")
    assert run(tmp_path, tmp_path / "empty.mp4") == 2
    line = error_line(capsys)
    assert "camera.source" in line and "empty.mp4" in line
    assert not (tmp_path / "out").exists()            # refused before the job began


def test_run_refuses_a_resolution_other_than_the_calibrations(tmp_path, capsys):
    calibration(tmp_path, 640, 480)
    frames = tmp_path / "frames"
    frames.mkdir()
    cv2.imwrite(str(frames / "0000.png"), np.zeros((720, 1280), np.uint8))
    assert run(tmp_path, frames) == 2
    line = error_line(capsys)
    assert "camera.width" in line and "640x480" in line and "1280x720" in line


def test_run_refuses_video_frames_of_another_size_than_the_calibrations(tmp_path, capsys):
    calibration(tmp_path)
    frames = tmp_path / "frames"
    frames.mkdir()
    cv2.imwrite(str(frames / "0000.png"), np.zeros((480, 640), np.uint8))
    assert run(tmp_path, frames) == 2
    line = error_line(capsys)
    assert "camera.source" in line and "640x480" in line


@pytest.mark.parametrize("which", ["intrinsics", "floor"])
def test_sim_validates_the_calibration_files_it_is_given(tmp_path, capsys, which):
    calibration(tmp_path)
    (tmp_path / f"{'camera' if which == 'intrinsics' else 'floor'}.yaml").write_text("junk: 1\n")
    text = TINY + '[camera]\nintrinsics = "camera.yaml"\nfloor = "floor.yaml"\n'
    assert sim(tmp_path, text) == 2
    assert f"camera.{which}" in error_line(capsys)


def test_a_live_camera_delivering_another_size_is_refused_before_connecting(tmp_path):
    """A camera may ignore the size asked of it: the size it reports is checked when it is
    opened, before any robot connects (a video file stands in for the device here)."""
    from mitotiani.runner.config import ConfigError
    from mitotiani.runner.real import check_delivered_size
    from mitotiani.vision import CameraSource
    path = tmp_path / "cam.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, (640, 480))
    for _ in range(3):
        writer.write(np.zeros((480, 640, 3), np.uint8))
    writer.release()
    calibration(tmp_path)
    source = CameraSource(str(path))
    try:
        with pytest.raises(ConfigError) as info:
            check_delivered_size(source, Intrinsics.load(tmp_path / "camera.yaml"), "lab.toml")
    finally:
        source.close()
    assert info.value.key == "camera.width" and "640x480" in info.value.reason


@settings(max_examples=30, deadline=None)
@given(baud=st.integers(-10**7, 10**7).filter(lambda b: b not in HC05_BAUDS))
def test_flash_never_builds_for_a_rate_the_radio_cannot_run(tmp_path_factory, baud):
    built = []
    original, fw.build_avr = fw.build_avr, lambda **kw: built.append(kw)
    port = tmp_path_factory.mktemp("flash") / "ttyUSB0"
    port.write_text("")
    try:
        assert main(["flash", "--port", str(port), "--baud", str(baud), "--dry-run"]) == 2
    finally:
        fw.build_avr = original
    assert built == []
