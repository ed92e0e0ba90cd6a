"""The typed config model: one error class whose dotted key points at a real place in the
file, one [[robots]] model for the runner and the links, and no import cycle."""
from __future__ import annotations

import copy
import subprocess
import sys

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.config import ConfigError, RobotConfig
from mitotiani.control.errors import ConfigError as ControlConfigError
from mitotiani.links.fleet_config import load_robots
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import load_config, parse_config, read_toml

PAPER, _, _ = read_toml(None)


def paper() -> dict:
    return copy.deepcopy(PAPER)


def refusal(d: dict) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        check_config(parse_config(d, "model.toml"))
    return info.value


def path_of(key: str) -> list:
    """"variants[4].perturbations[0].t1" -> ["variants", 4, "perturbations", 0, "t1"]."""
    out: list = []
    for part in key.split("."):
        name, *indices = part.replace("]", "").split("[")
        out += [name, *map(int, indices)]
    return out


def names_a_place_in(doc: dict, key: str) -> bool:
    """Every step but the last exists in the document; the last may be a missing key."""
    node = doc
    for step in path_of(key)[:-1]:
        try:
            node = node[step]
        except (KeyError, IndexError, TypeError):
            return False
    return True


def test_there_is_one_error_class():
    assert ConfigError is ControlConfigError


def test_the_runner_and_the_links_read_robots_with_one_model(tmp_path):
    path = tmp_path / "lab.toml"
    path.write_text('[[robots]]\nname = "a"\nmarker_id = 1\n')
    assert type(load_robots(path)[0]) is RobotConfig
    assert type(load_config().robots[0]) is RobotConfig


def test_an_unknown_key_lists_the_keys_of_its_table():
    d = paper()
    d["simulation"]["pose_nosie_m"] = 0.01
    err = refusal(d)
    assert err.key == "simulation.pose_nosie_m" and "pose_noise_m" in err.reason


def test_source_is_not_a_key_of_the_file():
    d = paper()
    d["source"] = "elsewhere.toml"
    assert refusal(d).key == "source"
    assert parse_config(paper(), "model.toml").source == "model.toml"


def test_an_error_deep_in_a_list_names_the_entry_and_the_value():
    d = paper()
    d["variants"][4]["perturbations"][0]["t1"] = "soon"
    err = refusal(d)
    assert err.key == "variants[4].perturbations[0].t1" and "'soon'" in err.reason
    assert str(err).startswith("model.toml: variants[4]")


def test_a_robot_description_path_is_taken_from_the_config_folder(tmp_path):
    d = paper()
    d["robots"][0]["description"] = "robots/mine.toml"
    with pytest.raises(ConfigError) as info:
        parse_config(d, "model.toml", base=tmp_path)
    assert info.value.key == "robots[0].description"
    assert str(tmp_path / "robots" / "mine.toml") in info.value.reason


def test_an_experiment_needs_every_marker_id_and_the_links_do_not():
    d = paper()
    del d["robots"][1]["marker_id"]
    assert refusal(d).key == "robots[1].marker_id"


def test_loading_the_robots_model_does_not_load_the_runner():
    code = ("import sys, mitotiani.links.fleet_config; "
            "sys.exit(any(m.startswith('mitotiani.runner') for m in sys.modules))")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


SECTIONS = ["experiment", "workspace", "stages", "camera", "controller", "formation",
            "simulation", "robots", "variants", "perturbations"]
values = st.one_of(st.none(), st.booleans(), st.integers(-3, 300),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=6),
                   st.lists(st.integers(-1, 5), max_size=4),
                   st.lists(st.lists(st.integers(0, 2), max_size=4), max_size=4),
                   st.dictionaries(st.sampled_from(["name", "agent", "t0", "kind"]),
                                   st.integers(0, 5), max_size=2))


@st.composite
def mutated_paper(draw) -> dict:
    """The paper config with a few values set or deleted anywhere, lists' entries included."""
    d = paper()
    d.setdefault("perturbations", [{"agent": 3, "t0": 18.0, "t1": 19.0, "reference": [0, 0]}])
    for _ in range(draw(st.integers(1, 3))):
        node = d[draw(st.sampled_from(SECTIONS))]
        if isinstance(node, list):
            if not node:
                continue
            node = node[draw(st.integers(0, len(node) - 1))]
        if not isinstance(node, dict):
            continue
        key = draw(st.one_of(st.sampled_from(sorted(node) or ["name"]),
                             st.text("abt_", min_size=1, max_size=4)))
        value = draw(values)
        if value is None:
            node.pop(key, None)
        else:
            node[key] = value
    return d


@settings(max_examples=60, deadline=None)
@given(doc=mutated_paper())
def test_any_document_is_accepted_or_refused_at_a_place_in_it(doc):
    """Never another exception, and the key of a refusal can be found in the file."""
    try:
        cfg = parse_config(doc, "fuzz.toml")
        check_config(cfg)
    except ConfigError as err:
        assert err.reason and str(err).startswith("fuzz.toml: "), err
        assert names_a_place_in(doc, err.key), err
    else:
        assert cfg.n == len(doc["robots"]) and len(cfg.runs()) >= 1
