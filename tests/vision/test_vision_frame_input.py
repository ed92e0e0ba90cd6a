"""What the localizer takes: 8-bit grey (H, W) or BGR (H, W, 3) frames at the calibrated
resolution. Anything else is refused naming its dtype and shape, also mid-run."""
import cv2
import numpy as np
import pytest

from mitotiani.vision import Frame, VisionError

from vision_world import make_localizer

POSES = np.array([[-1.2, 0.6, 0.3], [1.1, 0.5, -1.0]])
H, W = 720, 1280


@pytest.fixture(scope="module")
def grey(renderer):
    return renderer.render(POSES, range(2))


BAD = {
    "float32": lambda g: g.astype(np.float32),
    "float64": lambda g: g / 255.0,
    "uint16": lambda g: g.astype(np.uint16) * 256,
    "bool": lambda g: g > 127,
    "one channel": lambda g: g[..., None],
    "four channels": lambda g: cv2.cvtColor(g, cv2.COLOR_GRAY2BGRA),
    "int8 BGR": lambda g: cv2.cvtColor(g, cv2.COLOR_GRAY2BGR).astype(np.int8),
    "flat": lambda g: g.reshape(-1),
}


@pytest.mark.parametrize("name", BAD)
def test_a_frame_of_another_kind_is_refused_naming_dtype_and_shape(mapping, robot, grey, name):
    loc = make_localizer(mapping, robot, range(2))
    for k in range(3):                      # mid-run: nothing may slip through
        loc.update(Frame(k / 30, grey))
    bad = BAD[name](grey)
    with pytest.raises(VisionError) as info:
        loc.update(Frame(3 / 30, bad))
    message = str(info.value)
    assert str(bad.dtype) in message and str(bad.shape) in message
    assert "uint8" in message and "(H, W, 3)" in message
    assert loc.frames == 3


@pytest.mark.parametrize("image", [None, [[0, 1], [2, 3]]])
def test_a_frame_without_an_image_array_is_refused(mapping, robot, image):
    loc = make_localizer(mapping, robot, range(2))
    with pytest.raises(VisionError, match="frame image is (None|a list)"):
        loc.update(Frame(0.0, image))


def test_no_frame_at_all_is_refused(mapping, robot):
    loc = make_localizer(mapping, robot, range(2))
    with pytest.raises(VisionError, match="no frame"):
        loc.update(None)


def test_grey_and_bgr_frames_give_the_same_poses(mapping, robot, grey):
    a = make_localizer(mapping, robot, range(2)).update(Frame(0.0, grey))
    b = make_localizer(mapping, robot, range(2)).update(
        Frame(0.0, cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)))
    assert a.measured.all() and b.measured.all()
    np.testing.assert_allclose(a.raw, b.raw, atol=1e-9)


@pytest.mark.parametrize("shape", [(480, 640), (720, 1281), (721, 1280, 3)])
def test_a_frame_of_another_resolution_is_refused_naming_both(mapping, robot, shape):
    loc = make_localizer(mapping, robot, range(2))
    with pytest.raises(VisionError) as info:
        loc.update(Frame(0.0, np.zeros(shape, np.uint8)))
    assert f"{shape[1]}x{shape[0]}" in str(info.value) and "1280x720" in str(info.value)
