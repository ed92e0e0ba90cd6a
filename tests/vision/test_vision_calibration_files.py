"""Calibration files that are not what they should be: every failure is a VisionError
that names the file and what is wrong, never an OpenCV internal."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from mitotiani.vision import CameraPose, Intrinsics, VisionError

GOOD = Intrinsics(np.array([[900.0, 0, 640], [0, 905.0, 360], [0, 0, 1]]),
                  np.array([0.1, -0.05, 0.001, 0.0, 0.01]), 1280, 720, 0.3)
OPENCV_INTERNALS = ("exception set", "OpenCV(", "persistence", "Assertion failed")


def load_error(path, loader=Intrinsics.load) -> str:
    with pytest.raises(VisionError) as info:
        loader(path)
    msg = str(info.value)
    assert str(path) in msg
    assert not any(s in msg for s in OPENCV_INTERNALS), msg
    return msg


def good_text(tmp_path) -> str:
    GOOD.save(tmp_path / "good.yaml")
    return (tmp_path / "good.yaml").read_text()


def test_good_file_round_trips(tmp_path):
    GOOD.save(tmp_path / "c.yaml")
    back = Intrinsics.load(tmp_path / "c.yaml")
    np.testing.assert_array_equal(back.K, GOOD.K)
    assert (back.width, back.height) == (1280, 720)


@pytest.mark.parametrize("text,expect", [
    ("hello world\nthis is not yaml: [\n", "not OpenCV FileStorage YAML (line"),
    ("", "is empty"),
    ("%YAML:1.0\n---\nimage_width: 1280\n", "'camera_matrix' (3x3 matrix) is missing; the file holds image_width"),
    ("%YAML:1.0\n---\ncamera_matrix: \"abc\"\n", "'camera_matrix' must be a 3x3 !!opencv-matrix, got a string"),
    ("[1, 2, 3]\n", "not OpenCV FileStorage YAML"),
])
def test_text_that_is_not_intrinsics_is_refused_with_the_reason(tmp_path, text, expect):
    path = tmp_path / "camera.yaml"
    path.write_text(text)
    assert expect in load_error(path)


@pytest.mark.parametrize("drop,expect", [
    ("distortion_coefficients", "'distortion_coefficients' (5 matrix) is missing"),
    ("image_width", "'image_width' (a positive integer, pixels) is missing"),
])
def test_a_missing_entry_is_named(tmp_path, drop, expect):
    lines, out, skip = good_text(tmp_path).splitlines(), [], False
    for line in lines:          # drop the entry and its indented block
        if line.startswith(drop + ":"):
            skip = True
            continue
        if skip and line.startswith(" "):
            continue
        skip = False
        out.append(line)
    path = tmp_path / "camera.yaml"
    path.write_text("\n".join(out) + "\n")
    msg = load_error(path)
    assert expect in msg and "mitotiani calibrate camera" in msg


def test_a_matrix_that_is_not_a_camera_matrix_is_refused(tmp_path):
    Intrinsics(np.zeros((3, 3)), GOOD.dist, 1280, 720).save(tmp_path / "c.yaml")
    assert "fx > 0" in load_error(tmp_path / "c.yaml")


def test_a_floor_file_given_as_intrinsics_and_back(tmp_path):
    CameraPose(np.zeros(3), np.array([0.0, 0.0, 2.0])).save(tmp_path / "floor.yaml")
    GOOD.save(tmp_path / "camera.yaml")
    assert "'camera_matrix'" in load_error(tmp_path / "floor.yaml")
    assert "'rvec'" in load_error(tmp_path / "camera.yaml", CameraPose.load)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.one_of(st.binary(max_size=200),
                      st.text(max_size=200).map(str.encode),
                      st.integers(0, 400).map(lambda k: b"%YAML:1.0\n---\n" + bytes(range(256))[:k])))
def test_arbitrary_bytes_give_a_vision_error_or_load(tmp_path, data):
    path = tmp_path / "any.yaml"
    path.write_bytes(data)
    try:
        Intrinsics.load(path)
    except VisionError as exc:
        assert str(path) in str(exc)
        assert not any(s in str(exc) for s in OPENCV_INTERNALS), str(exc)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, 2000))
def test_a_truncated_intrinsics_file_is_refused_clearly_or_loads_whole(tmp_path, cut):
    text = good_text(tmp_path)
    path = tmp_path / "cut.yaml"
    path.write_text(text[:cut])
    try:
        back = Intrinsics.load(path)
    except VisionError as exc:
        assert str(path) in str(exc)
        assert not any(s in str(exc) for s in OPENCV_INTERNALS), str(exc)
    else:
        np.testing.assert_array_equal(back.K, GOOD.K)


def test_a_run_config_with_garbage_intrinsics_names_the_key_and_the_file(tmp_path):
    import dataclasses

    from mitotiani.runner.config import ConfigError, load_config
    from mitotiani.runner.real import plane_mapping

    (tmp_path / "camera.yaml").write_text("not a calibration\n")
    CameraPose(np.zeros(3), np.array([0.0, 0.0, 2.0])).save(tmp_path / "floor.yaml")
    cfg = load_config()
    cfg = dataclasses.replace(cfg, camera=dataclasses.replace(
        cfg.camera, intrinsics=str(tmp_path / "camera.yaml"), floor=str(tmp_path / "floor.yaml")))
    with pytest.raises(ConfigError) as info:
        plane_mapping(cfg)
    assert info.value.key == "camera.intrinsics"
    assert str(tmp_path / "camera.yaml") in info.value.reason


@pytest.mark.parametrize("drop", ["rows", "cols", "dt", "data"])
def test_a_matrix_missing_a_field_is_refused_not_a_crash(tmp_path, drop):
    # OpenCV 5.1's FileNode.mat() aborts the process on a matrix without 'cols'.
    lines = [line for line in good_text(tmp_path).splitlines()
             if not (line.strip().startswith(drop + ":") and "camera_matrix" not in line)]
    path = tmp_path / "camera.yaml"
    path.write_text("\n".join(lines) + "\n")
    assert "!!opencv-matrix" in load_error(path)


def test_a_matrix_with_the_wrong_count_of_data_is_refused(tmp_path):
    text = good_text(tmp_path).replace("rows: 3", "rows: 4", 1)
    path = tmp_path / "camera.yaml"
    path.write_text(text)
    assert "'camera_matrix' must be a 3x3 !!opencv-matrix" in load_error(path)
