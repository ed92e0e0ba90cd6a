"""Config validation: each config that cannot run is refused naming the key and the reason."""
from __future__ import annotations

import copy

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ConfigError, load_config, parse_config, read_toml

PAPER, _, _ = read_toml(None)


def paper() -> dict:
    return copy.deepcopy(PAPER)


def refuse(data: dict, simulated: bool = True) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        check_config(parse_config(data, "test.toml"), simulated=simulated)
    return info.value


def test_paper_config_is_the_default_and_valid():
    cfg = load_config()
    assert cfg.n == 4 and cfg.controller.alpha == 0.25
    assert cfg.workspace_m == (4.13, 2.32)
    assert (cfg.camera.width, cfg.camera.height, cfg.camera.fps) == (1280, 720, 30)
    assert [r.name for r in cfg.runs()] == ["full", "ring", "tree", "no_consensus",
                                            "perturbation_consensus", "perturbation_no_consensus"]
    pert = cfg.runs()[-1]
    assert not pert.controller.consensus
    assert pert.perturbations[0].agent == 2      # the paper's ξ_3D, 0-based
    assert (pert.perturbations[0].t0, pert.perturbations[0].t1) == (18.0, 19.0)


def test_unknown_topology():
    d = paper()
    d["controller"]["topology"] = "hypercube"
    err = refuse(d)
    assert err.key == "controller.topology" and "hypercube" in err.reason


def test_unknown_topology_in_a_variant():
    d = paper()
    d["variants"][1]["topology"] = "mesh"
    assert refuse(d).key == "variants[1].topology"


def test_adjacency_of_wrong_size():
    d = paper()
    del d["controller"]["topology"]
    d["controller"]["adjacency"] = [[0, 1, 0], [1, 0, 1], [0, 1, 0]]
    err = refuse(d)
    assert err.key == "controller.adjacency" and "4x4" in err.reason


def test_asymmetric_adjacency_is_refused_by_the_controller_check():
    d = paper()
    del d["controller"]["topology"]
    d["controller"]["adjacency"] = [[0, 1, 0, 0], [0, 0, 1, 0], [0, 1, 0, 1], [0, 0, 1, 0]]
    d.pop("variants")
    err = refuse(d)
    assert err.key == "controller.adjacency" and "symmetric" in err.reason


@pytest.mark.parametrize("alpha", [0, -0.25])
def test_alpha_not_positive(alpha):
    d = paper()
    d["controller"]["alpha"] = alpha
    err = refuse(d)
    assert err.key == "controller.alpha" and "> 0" in err.reason


def test_marker_id_used_twice():
    d = paper()
    d["robots"][3]["marker_id"] = 1
    err = refuse(d)
    assert err.key == "robots[3].marker_id" and "robots[0]" in err.reason


def test_formation_puts_two_robots_on_the_same_point():
    d = paper()
    d["formation"] = {"kind": "offsets", "offsets": [[1, 0], [0, 1], [-1, 0], [0, 1]]}
    err = refuse(d)
    assert err.key == "formation" and "apart" in err.reason


def test_formation_that_leaves_the_workspace():
    d = paper()
    d["formation"]["center_amplitude_m"] = 1.5      # orbit reaches y = ±1.8 m > 1.16 m
    err = refuse(d)
    assert err.key == "formation" and "outside" in err.reason


def test_too_many_robots_for_the_workspace():
    d = paper()
    d["robots"] = [{"name": f"r{i}", "marker_id": i} for i in range(200)]
    d["formation"] = {"kind": "offsets", "radius_m": 0.001,
                      "offsets": [[i % 20 * 100.0, i // 20 * 100.0] for i in range(200)]}
    d["camera"]["dictionary"] = "DICT_4X4_250"
    d.pop("variants")
    err = refuse(d)
    assert err.key == "robots" and "do not fit" in err.reason


def test_marker_id_not_rendered():
    d = paper()
    d["robots"][2]["marker_id"] = 50                 # DICT_4X4_50 has ids 0..49
    err = refuse(d)
    assert err.key == "robots[2].marker_id" and "0..49" in err.reason


def test_port_that_does_not_exist_on_a_real_run(tmp_path):
    d = paper()
    floor = tmp_path / "floor.yaml"
    floor.write_text("%YAML:1.0\n")
    d["camera"].update(source=str(floor), floor=str(floor))
    for i, r in enumerate(d["robots"]):
        r["port"] = f"/dev/rfcomm-mitotiani-test-{i}"
    err = refuse(d, simulated=False)
    assert err.key == "robots[0].port" and "does not exist" in err.reason


def test_sim_port_naming_no_robot():
    d = paper()
    d["robots"][1]["port"] = "sim://r9"
    err = refuse(d)
    assert err.key == "robots[1].port" and "r9" in err.reason


def test_perturbation_agent_out_of_range():
    d = paper()
    d["variants"][4]["perturbations"][0]["agent"] = 7
    assert refuse(d).key == "variants[4].perturbations[0].agent"


def test_unknown_key_is_named():
    d = paper()
    d["controller"]["gain"] = 1.0
    assert refuse(d).key == "controller.gain"


@settings(max_examples=40, deadline=None)
@given(key=st.sampled_from(["experiment", "controller", "formation", "simulation", "stages",
                            "workspace", "camera"]),
       data=st.data(),
       value=st.one_of(st.integers(), st.floats(allow_nan=True), st.text(max_size=5),
                       st.booleans(), st.lists(st.integers(), max_size=3)))
def test_any_mutated_value_is_accepted_or_refused_by_key(key, data, value):
    """Whatever lands in a config section, the outcome is a valid config or a ConfigError
    naming that section; never another exception."""
    d = paper()
    name = data.draw(st.one_of(st.sampled_from(sorted(d[key])),
                               st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12)))
    d[key][name] = value
    try:
        check_config(parse_config(d, "fuzz.toml"))
    except ConfigError as err:
        # A check between two sections names the one to change together with the other in
        # its reason: a smaller workspace refuses the formation that no longer fits it.
        coupled = {"workspace": ("formation",), "formation": ("workspace",)}.get(key, ())
        assert err.key.split(".")[0].split("[")[0] in (key, "robots", "variants", *coupled), err
