"""Configs that parse but cannot work are refused before anything moves: a perturbation
reference off the floor, a formation faster than its robots, a sampled loop (camera rate,
latency, one frame of delay) that the continuous-time check passes but that oscillates."""
from __future__ import annotations

import copy

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ConfigError, parse_config, read_toml

PAPER, _, _ = read_toml(None)


def paper() -> dict:
    return copy.deepcopy(PAPER)


def refuse(data: dict) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        check_config(parse_config(data, "test.toml"), simulated=True)
    return info.value


def accept(data: dict) -> None:
    check_config(parse_config(data, "test.toml"), simulated=True)


def test_the_paper_config_passes_every_check():
    accept(paper())


def test_a_perturbation_reference_outside_the_workspace_names_the_variant_key():
    d = paper()
    d["variants"][4]["perturbations"][0]["reference"] = [50.0, 50.0]
    err = refuse(d)
    assert err.key == "variants[4].perturbations[0].reference"
    assert "50" in err.reason and "workspace" in err.reason


def test_a_top_level_perturbation_reference_outside_the_workspace_names_its_key():
    d = paper()
    d.pop("variants")
    d["perturbations"] = [{"agent": 3, "t0": 18.0, "t1": 19.0, "reference": [0.0, -1.2]}]
    err = refuse(d)
    assert err.key == "perturbations[0].reference"


@settings(max_examples=25, deadline=None)
@given(x=st.floats(-1.9, 1.9), y=st.floats(-1.0, 1.0))
def test_a_perturbation_reference_on_the_floor_is_accepted(x, y):
    d = paper()
    d["variants"][4]["perturbations"][0]["reference"] = [x, y]
    accept(d)


def test_a_formation_faster_than_the_robots_is_refused_naming_the_rate():
    d = paper()
    d["formation"]["rotation_rate_rad_s"] = 3.5 / 0.3    # 3.5 m/s on the 0.3 m circle
    err = refuse(d)
    assert err.key == "formation"
    assert "m/s" in err.reason and "0.54" in err.reason


def test_the_paper_formation_leaves_the_speed_margin():
    from mitotiani.runner.checks import SPEED_MARGIN
    # 0.14 m/s of the centre + 0.18 m/s of the rotation, against 0.54 m/s robots
    assert 0.32 <= SPEED_MARGIN * 25.0 * 0.0215


def test_a_large_alpha_is_refused_by_the_sampled_loop_naming_the_largest_stable_alpha():
    d = paper()
    d["controller"]["alpha"] = 100.0
    err = refuse(d)
    assert err.key == "controller.alpha"
    assert "30 Hz" in err.reason and "largest stable" in err.reason


def test_heavy_adjacency_weights_are_refused_naming_the_adjacency():
    d = paper()
    d.pop("variants")
    w = 200.0
    d["controller"] = {"alpha": 0.25, "adjacency": [[0, w, 0, w], [w, 0, w, 0],
                                                    [0, w, 0, w], [w, 0, w, 0]]}
    err = refuse(d)
    assert err.key == "controller.adjacency"
    assert "largest stable" in err.reason


def test_a_variant_graph_is_named_by_its_variant():
    d = paper()
    d["variants"][1] = {"name": "ring", "edges": [[0, 1, 90.0], [1, 2], [2, 3], [3, 0]]}
    err = refuse(d)
    assert err.key == "variants[1].edges"


def test_a_longer_camera_latency_lowers_the_stable_gain():
    d = paper()
    d["controller"]["alpha"] = 6.0
    accept(copy.deepcopy(d))
    d["camera"]["latency_s"] = 0.5
    assert refuse(d).key == "controller.alpha"


@pytest.mark.parametrize("fps", [0.01, 1.0, 1e5, 1e9])
def test_camera_rates_the_loop_cannot_keep_are_refused(fps):
    d = paper()
    d["camera"]["fps"] = fps
    err = refuse(d)
    assert err.key == "camera.fps" and "between" in err.reason


@pytest.mark.parametrize("width", [0, -1, -1280])
def test_camera_width_must_be_positive(width):
    d = paper()
    d["camera"]["width"] = width
    assert refuse(d).key == "camera.width"
