"""Frame sources: one interface over folders, videos, callbacks; clear errors."""
import cv2
import numpy as np
import pytest

from mitotiani.vision import (CallbackSource, CameraSource, Frame, ImageFolderSource,
                              VideoFileSource, VisionError, open_source)


def frames(n, shape=(48, 64)):
    return [np.full(shape, 20 * k, np.uint8) for k in range(n)]


def test_image_folder_in_name_order_with_fps_timestamps(tmp_path):
    for k, img in enumerate(frames(4)):
        cv2.imwrite(str(tmp_path / f"f{3 - k}.png"), img)  # names in reverse of content
    (tmp_path / "notes.txt").write_text("ignored")
    with ImageFolderSource(tmp_path, fps=20.0) as src:
        got = list(src)
    assert [f.timestamp_s for f in got] == [0.0, 0.05, 0.1, 0.15]
    assert [int(f.image[0, 0]) for f in got] == [60, 40, 20, 0]


def test_video_file_frames_and_timestamps(tmp_path):
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (64, 48))
    assert writer.isOpened()
    for img in frames(5):
        writer.write(cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
    writer.release()
    with open_source(str(path)) as src:
        assert isinstance(src, VideoFileSource)
        got = list(src)
    assert len(got) == 5
    np.testing.assert_allclose([f.timestamp_s for f in got], np.arange(5) / 25.0, atol=1e-6)
    assert abs(int(got[3].image[..., 0].mean()) - 60) <= 3


def test_callback_source_is_the_simulator_seam():
    rendered = iter([(0.0, np.zeros((4, 4), np.uint8)), (1 / 30, np.ones((4, 4), np.uint8))])
    closed = []
    src = CallbackSource(lambda: next(rendered, None), on_close=lambda: closed.append(True))
    with src:
        got = list(src)
    assert [f.timestamp_s for f in got] == [0.0, 1 / 30] and all(isinstance(f, Frame) for f in got)
    assert closed == [True]
    again = CallbackSource.from_iterable([Frame(2.0, np.zeros((2, 2), np.uint8))])
    assert again.read().timestamp_s == 2.0 and again.read() is None


def test_missing_inputs_name_the_problem(tmp_path):
    with pytest.raises(VisionError, match="does not exist"):
        ImageFolderSource(tmp_path / "nope")
    with pytest.raises(VisionError, match="holds no images"):
        ImageFolderSource(tmp_path)
    with pytest.raises(VisionError, match="does not exist"):
        VideoFileSource(tmp_path / "none.mp4")
    (tmp_path / "bad.mp4").write_bytes(b"not a video")
    with pytest.raises(VisionError, match="cannot decode"):
        VideoFileSource(tmp_path / "bad.mp4")
    with pytest.raises(VisionError, match="cannot open camera"):
        CameraSource("/dev/video-not-there")
    with pytest.raises(VisionError, match="no such camera"):
        open_source(str(tmp_path / "missing-thing"))
    (tmp_path / "broken.png").write_bytes(b"garbage")
    with pytest.raises(VisionError, match="cannot read image"):
        ImageFolderSource(tmp_path).read()
