"""[[robots]] key: resolved before anything moves, passed to the links, given to the
simulated firmware as a flashed robot has it; a host key that is not the robot's is
refused naming the robot and the key file."""
from __future__ import annotations

import logging
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mitotiani.config import ConfigError
from mitotiani.keys import RobotKey, load_key, new_key
from mitotiani.links import LinkManager
from mitotiani.links.fleet import FleetError
from mitotiani.links.errors import WrongKey
from mitotiani.links.fleet_config import parse_robots

world_mod = pytest.importorskip("mitotiani_sim.world")


@pytest.fixture
def store(tmp_path, monkeypatch):
    folder = tmp_path / "store"
    monkeypatch.setenv("MITOTIANI_KEYSTORE", str(folder))
    new_key("r1")
    new_key("r2")
    return folder


def test_a_key_name_or_file_resolves_and_a_missing_one_names_robot_and_file(store, tmp_path):
    new_key("own", tmp_path / "cfg")
    robots = parse_robots({"robots": [{"name": "a", "port": "sim://a", "key": "r1"},
                                      {"name": "b", "port": "sim://b", "key": "own.key"},
                                      {"name": "c", "port": "sim://c"}]}, "lab.toml", tmp_path / "cfg")
    assert robots[0].key.path == store / "r1.key" and robots[1].key.path == tmp_path / "cfg" / "own.key"
    assert robots[2].key is None
    with pytest.raises(ConfigError) as err:
        parse_robots({"robots": [{"name": "a", "key": "r1"}, {"name": "zed", "key": "r9"}]},
                     "lab.toml", tmp_path)
    text = str(err.value)
    assert "robots[1].key" in text and "zed" in text and str(store / "r9.key") in text
    assert "keys new r9" in text


def test_the_links_sign_with_the_configured_key_and_unkeyed_real_links_warn_once(store, caplog):
    robots = parse_robots({"robots": [{"name": "a", "port": "socket://127.0.0.1:1", "key": "r1"},
                                      {"name": "b", "port": "socket://127.0.0.1:2"},
                                      {"name": "c", "port": "/dev/rfcomm7"},
                                      {"name": "d", "port": "sim://d"}]}, "lab.toml", None)
    with caplog.at_level(logging.WARNING, logger="mitotiani"):
        fleet = LinkManager(robots)
    assert fleet["a"]._key == load_key(store / "r1.key") and str(store / "r1.key") in fleet["a"].key_source
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "test key" in warnings[0]
    assert re.search(r"robot\(s\) (.*?) have no key", warnings[0]).group(1) == "b, c"  # not sim://d


def _world(keys, names, backend):
    try:
        return world_mod.World([[0.3 * i, 0, 0] for i in range(len(names))], names=names,
                               robot_keys=keys, robot_ids=list(range(len(names))), backend=backend)
    except Exception as exc:  # noqa: BLE001 - no toolchain for this backend here
        pytest.skip(f"{backend} firmware not available: {str(exc).splitlines()[0]}")


@pytest.mark.parametrize("backend", ["sil", "pil"])
def test_simulated_robots_with_their_keys_run_and_a_host_with_another_key_is_refused(store, backend):
    robots = parse_robots({"robots": [{"name": "a", "port": "sim://a", "key": "r1", "marker_id": 0},
                                      {"name": "b", "port": "sim://b", "key": "r2", "marker_id": 1}]},
                          "lab.toml", None)
    r1, r2 = load_key(store / "r1.key"), load_key(store / "r2.key")
    with _world([r1, r2], ["a", "b"], backend) as world:
        fleet = LinkManager(robots, clock=world.now)
        step = lambda: world.advance(0.01)  # noqa: E731
        try:
            fleet.connect_all(step=step)
            fleet.configure_all(step=step)
        finally:
            fleet.close()
    with _world([r1, r1], ["a", "b"], backend) as world:             # b was flashed with r1's key
        fleet = LinkManager(robots, clock=world.now)
        step = lambda: world.advance(0.01)  # noqa: E731
        try:
            fleet.connect_all(step=step)
            with pytest.raises(FleetError) as err:
                fleet.configure_all(step=step, timeout_s=2.0)
        finally:
            fleet.close()
    assert list(err.value.failures) == ["b"]
    text = str(err.value)
    assert "robot b" in text and str(store / "r2.key") in text
    assert r1.hex() not in text and r2.hex() not in text
    assert isinstance(fleet["b"].last_error, WrongKey)


def test_a_robot_key_holds_no_key_bytes(store):
    where = RobotKey("r1", store / "r1.key")
    assert load_key(where.path).hex() not in repr(where) + str(where)


@given(value=st.one_of(st.text(max_size=40), st.integers(), st.booleans(), st.lists(st.text(max_size=3))))
@settings(max_examples=150, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_any_key_value_resolves_to_a_readable_key_or_one_error_naming_the_key(store, tmp_path, value):
    try:
        robots = parse_robots({"robots": [{"name": "zed", "key": value}]}, "lab.toml", tmp_path)
    except ConfigError as exc:
        assert "robots[0].key" in str(exc)
        return
    assert len(robots[0].key.load()) == 16


def test_robots_simulate_flashes_each_robot_with_its_config_key(store, tmp_path, capsys):
    """`robots --simulate` on a keyed lab file: each simulated robot holds its entry's key,
    so the host's signed config is accepted (with the test key it would be WrongKey)."""
    from mitotiani.cli.main import main
    lab = tmp_path / "lab.toml"
    lab.write_text('[[robots]]\nname = "r1"\nport = "sim://r1"\nmarker_id = 1\nkey = "r1"\n'
                   '[[robots]]\nname = "r2"\nport = "sim://r2"\nmarker_id = 2\nkey = "r2"\n')
    code = main(["robots", "--config", str(lab), "--simulate", "--configure", "--listen", "0.5"])
    captured = capsys.readouterr()
    assert code == 0, captured.out + captured.err
    rows = [line for line in captured.out.splitlines() if line.startswith(("r1", "r2"))]
    assert len(rows) == 2 and all("ready" in row for row in rows), captured.out
    assert "WrongKey" not in captured.out and "key" not in captured.err.lower()
