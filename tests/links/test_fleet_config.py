"""The [[robots]] tables and --port URLs that say which robots to talk to; the tables are
read by the experiment config's model, so errors are the same ConfigError."""
from __future__ import annotations

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani.config import ConfigError
from mitotiani.links.fleet_config import load_robots, parse_robots, robots_from_urls


def test_minimal_lab_file_reads_name_port_marker(tmp_path):
    path = tmp_path / "lab.toml"
    path.write_text('[camera]\nsource = "0"\n\n[[robots]]\nname = "a"\nport = "/dev/rfcomm0"\nmarker_id = 4\n'
                    '\n[[robots]]\nname = "b"\n')
    a, b = load_robots(path)
    assert (a.name, a.port, a.marker_id) == ("a", "/dev/rfcomm0", 4)
    assert (b.name, b.port, b.marker_id) == ("b", "sim://b", None)
    assert a.description.name == "mitotiani_v1"


@pytest.mark.parametrize("robots, key, words", [
    ([], "robots", "at least one"),
    ([{"name": "a"}, {"name": "a"}], "robots[1].name", "already used"),
    ([{"name": "a", "marker_id": 3}, {"name": "b", "marker_id": 3}], "robots[1].marker_id", "already used"),
    ([{"name": "a", "marker_id": -1}], "robots[0].marker_id", ">= 0"),
    ([{"name": "a", "prot": "COM5"}], "robots[0].prot", "unknown key"),
    ([{"name": ""}], "robots[0].name", "non-empty"),
    ([{"name": "a", "port": 5}], "robots[0].port", "URL"),
    ([{"name": "a", "description": "no_such_robot"}], "robots[0].description", "no_such_robot"),
])
def test_bad_robot_tables_name_the_key(robots, key, words):
    with pytest.raises(ConfigError) as info:
        parse_robots({"robots": robots}, "lab.toml")
    assert f"lab.toml: {key}:" in str(info.value) and words in str(info.value)


def test_missing_and_broken_files_are_named(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_robots(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[robots]\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_robots(bad)


def test_urls_become_numbered_robots_and_duplicates_are_refused():
    entries = robots_from_urls(["loop://", "socket://127.0.0.1:7001"])
    assert [(e.name, e.port) for e in entries] == [("robot1", "loop://"), ("robot2", "socket://127.0.0.1:7001")]
    with pytest.raises(ConfigError, match="twice"):
        robots_from_urls(["COM5", "COM5"])


toml_scalars = st.one_of(st.none(), st.booleans(), st.integers(-3, 300), st.floats(allow_nan=True),
                         st.text(max_size=12))
robot_tables = st.dictionaries(st.sampled_from(["name", "port", "marker_id", "description", "speed"]),
                               toml_scalars, max_size=5)


@settings(max_examples=150, deadline=None)
@given(data=st.one_of(st.dictionaries(st.just("robots"), st.lists(robot_tables, max_size=4)),
                      st.dictionaries(st.just("robots"), toml_scalars)))
def test_any_robots_table_is_accepted_or_refused_by_key(data):
    try:
        entries = parse_robots({k: v for k, v in data.items() if v is not None}, "fuzz.toml")
    except ConfigError as exc:
        assert str(exc).startswith("fuzz.toml: robots")
    else:
        names = [e.name for e in entries]
        assert len(set(names)) == len(names) and all(isinstance(e.port, str) and e.port for e in entries)
        markers = [e.marker_id for e in entries if e.marker_id is not None]
        assert len(set(markers)) == len(markers) and all(m >= 0 for m in markers)
