"""The localizer with per-robot marker placements: rendered robots whose markers sit off
their axles are reported at their axle centres; without placements nothing changes; and
the marker calibration file is read against the config's robots, or refused by key."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.config import ConfigError, parse_config
from mitotiani.config.markers import load_markers, markers_text
from mitotiani.vision import Frame, Localizer, VisionError
from mitotiani_sim.fleet import marker_poses

from vision_world import angle_error, make_localizer, spread_poses

PLACEMENTS = np.array([[0.003, -0.002, 0.035], [-0.0025, 0.001, -0.02], [0.0, 0.003, 0.01]])


def test_axle_centres_are_reported_for_markers_off_their_axles(renderer, mapping, robot):
    axles = spread_poses(np.random.default_rng(3), 3)
    image = renderer.render(marker_poses(axles, PLACEMENTS), range(3))
    plain = make_localizer(mapping, robot, range(3))
    placed = Localizer(mapping, range(3), marker_height_m=robot.geometry.height_m,
                       marker_size_m=robot.geometry.marker_size_m, placements=PLACEMENTS)
    for k in range(3):
        a, b = plain.update(Frame(k / 30, image)), placed.update(Frame(k / 30, image))
    pos_err = np.hypot(*(b.poses[:, :2] - axles[:, :2]).T)
    assert pos_err.max() < 5e-4, pos_err                     # a few mm off without them
    assert np.hypot(*(a.poses[:, :2] - axles[:, :2]).T).min() > 2e-3
    # The heading is the marker's minus its rotation (the detection's own accuracy is
    # tested in test_vision_accuracy.py).
    assert angle_error(b.poses[:, 2], a.poses[:, 2] - PLACEMENTS[:, 2]).max() < 1e-12
    assert np.degrees(angle_error(b.poses[:, 2], axles[:, 2])).max() < 1.0
    np.testing.assert_array_equal(a.raw, b.raw)              # raw: the markers, as measured
    np.testing.assert_array_equal(a.valid, b.valid)


def test_bad_placements_are_refused_by_the_localizer(mapping, robot):
    kw = dict(marker_height_m=robot.geometry.height_m, marker_size_m=robot.geometry.marker_size_m)
    with pytest.raises(VisionError, match=r"each of the 3 robots, got shape \(2, 3\)"):
        Localizer(mapping, range(3), placements=PLACEMENTS[:2], **kw)
    bad = PLACEMENTS.copy()
    bad[1, 0] = np.nan
    with pytest.raises(VisionError, match=r"placements\[1\] .*not finite"):
        Localizer(mapping, range(3), placements=bad, **kw)


def _config(tmp_path: Path, markers: str | None) -> object:
    data = {"robots": [{"name": "r1", "marker_id": 1}, {"name": "r2", "marker_id": 2},
                       {"name": "r3", "marker_id": 5}],
            "camera": {} if markers is None else {"markers": "markers.toml"}}
    if markers is not None:
        (tmp_path / "markers.toml").write_text(markers)
    return parse_config(data, str(tmp_path / "lab.toml"), tmp_path)


names = st.text(st.characters(codec="utf-8", exclude_characters="\0"), min_size=1, max_size=12)


@settings(max_examples=40, deadline=None)
@given(name=names, dx=st.floats(-0.04, 0.04), dy=st.floats(-0.04, 0.04),
       rot=st.floats(-math.pi, math.pi))
def test_the_written_file_reads_back_for_any_robot_name(tmp_path_factory, name, dx, dy, rot):
    tmp = tmp_path_factory.mktemp("m")
    cfg = parse_config({"robots": [{"name": name, "marker_id": 3}, {"name": name + "x", "marker_id": 4}]},
                       "lab.toml", tmp)
    path = tmp / "markers.toml"
    path.write_text(markers_text([(name, 3, dx, dy, rot)]))
    got = load_markers(path, cfg.robots)
    assert abs(got[0, 0] - dx) <= 1e-6 and abs(got[0, 1] - dy) <= 1e-6
    assert abs(math.remainder(got[0, 2] - rot, 2 * math.pi)) < 1e-5
    assert (got[1] == 0).all()                     # not listed: marker on the axle


def test_config_paths_resolve_beside_the_config_and_absent_means_none(tmp_path):
    from mitotiani.config.markers import config_placements
    assert config_placements(_config(tmp_path, None)) is None
    cfg = _config(tmp_path, markers_text([("r2", 2, 0.001, -0.002, math.radians(2))]))
    assert cfg.camera.markers == str(tmp_path / "markers.toml")
    np.testing.assert_allclose(config_placements(cfg), [[0, 0, 0], [0.001, -0.002, math.radians(2)], [0, 0, 0]])


def _entry(**change) -> str:
    e = {"name": '"r1"', "marker_id": "1", "dx_m": "0.001", "dy_m": "0.0", "rotation_deg": "1.0", **change}
    return "[[robots]]\n" + "".join(f"{k} = {v}\n" for k, v in e.items() if v is not None)


@pytest.mark.parametrize("text, key, reason", [
    (_entry(name='"r9"'), "robots[0].name", "'r9' is not a robot of the config"),
    (_entry() + _entry(), "robots[1].name", "already listed at robots[0]"),
    (_entry(marker_id="2"), "robots[0].marker_id", "carries marker 1 in the config, not 2"),
    (_entry(dx_m="3.0"), "robots[0].dx_m", "off the robot"),
    (_entry(dy_m="nan"), "robots[0].dy_m", "must be finite"),
    (_entry(rotation_deg="200"), "robots[0].rotation_deg", "must be <= 180"),
    (_entry(rotation_deg=None), "robots[0].rotation_deg", "missing"),
    (_entry(dx_m='"1mm"'), "robots[0].dx_m", "expected a number"),
    (_entry(offset="1"), "robots[0].offset", "unknown key"),
    ("robots = 3\n", "robots", "expected a list"),
    ("[[robots]\n", "<file>", "not valid TOML"),
])
def test_bad_marker_files_are_refused_naming_the_key(tmp_path, text, key, reason):
    from mitotiani.config.markers import config_placements
    cfg = _config(tmp_path, text)
    with pytest.raises(ConfigError, match=re.escape(reason)) as err:
        config_placements(cfg)
    assert err.value.key == key and err.value.source.endswith("markers.toml")


def test_a_missing_marker_file_is_refused_before_a_run(tmp_path):
    from mitotiani.runner.checks import check_config
    cfg = _config(tmp_path, "")
    (tmp_path / "markers.toml").unlink()
    with pytest.raises(ConfigError, match="camera.markers: file .* does not exist .*calibrate markers"):
        check_config(cfg)


values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10 ** 20, 10 ** 20),
                   st.booleans(), st.text(max_size=5), st.lists(st.integers(), max_size=2))


@settings(max_examples=80, deadline=None)
@given(entries=st.lists(st.dictionaries(st.sampled_from(["name", "marker_id", "dx_m", "dy_m",
                                                         "rotation_deg", "extra"]), values),
                        max_size=3))
def test_any_marker_file_reads_as_placements_or_one_config_error(tmp_path_factory, entries):
    import tomllib
    tmp = tmp_path_factory.mktemp("f")
    cfg = parse_config({"robots": [{"name": "r1", "marker_id": 1}]}, "lab.toml", tmp)
    path = tmp / "markers.toml"
    text = "".join("[[robots]]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in e.items()) for e in entries)
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return                  # not TOML: read_toml's own error, tested elsewhere
    path.write_text(text)
    try:
        got = load_markers(path, cfg.robots)
    except ConfigError as exc:
        assert exc.source == str(path) and exc.key
        return
    assert got.shape == (1, 3) and np.isfinite(got).all()
    assert math.hypot(*got[0, :2]) <= cfg.robots[0].description.geometry.body_radius_m


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return '"' + "".join(f"\\u{ord(c):04x}" for c in v) + '"'
    if isinstance(v, list):
        return "[" + ", ".join(map(str, v)) + "]"
    return str(v)
