"""The keystore: fresh keys in 0600 files, refused overwrites, refused loose permissions,
names and fingerprints listed, never a key in a message."""
from __future__ import annotations

import os
import stat

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani.cli.main import main
from mitotiani.keys import (KEY_BYTES, KeystoreError, default_keystore, fingerprint, key_file,
                            list_keys, load_key, new_key, resolve_key)
from mitotiani.links.frame_auth import KEY_SIZE


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_a_new_key_is_fresh_private_and_refuses_to_be_overwritten(tmp_path):
    store = tmp_path / "made" / "keys"
    path = new_key("r1", store)
    assert path == store / "r1.key"
    assert _mode(path) == 0o600 and _mode(store) == 0o700 and _mode(store.parent) == 0o700
    key = load_key(path)
    assert len(key) == KEY_BYTES == KEY_SIZE
    assert load_key(new_key("r2", store)) != key
    with pytest.raises(KeystoreError, match="--force"):
        new_key("r1", store)
    assert load_key(path) == key                     # refused: the old key is untouched
    replaced = new_key("r1", store, force=True)
    assert load_key(replaced) != key and _mode(replaced) == 0o600
    assert sorted(p.name for p in store.iterdir()) == ["r1.key", "r2.key"]   # no temporary left


def test_a_new_key_is_private_whatever_the_umask(tmp_path):
    old = os.umask(0)
    try:
        path = new_key("r1", tmp_path / "keys")
    finally:
        os.umask(old)
    assert _mode(path) == 0o600 and _mode(tmp_path / "keys") == 0o700


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o660, 0o644])
def test_a_key_readable_by_others_is_refused_naming_the_file_and_the_chmod(tmp_path, mode):
    path = new_key("r1", tmp_path)
    key = load_key(path)
    os.chmod(path, mode)
    with pytest.raises(KeystoreError) as err:
        load_key(path)
    assert f"chmod 600 {path}" in str(err.value) and key.hex() not in str(err.value)


def test_default_keystore_honours_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("MITOTIANI_KEYSTORE", raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "xdg"))
    assert default_keystore() == tmp_path / "xdg" / "mitotiani" / "keys"
    monkeypatch.setenv("MITOTIANI_KEYSTORE", str(tmp_path / "lab"))
    assert default_keystore() == tmp_path / "lab"


@given(st.text(max_size=80))
def test_key_names_that_are_not_plain_file_names_are_refused(name):
    try:
        path = key_file(name)
    except KeystoreError as exc:
        assert repr(name) in str(exc)
        return
    assert path.name == f"{name}.key" and "/" not in name and name not in (".", "..")


@settings(max_examples=50)
@given(st.binary(max_size=200))
def test_a_damaged_key_file_is_refused_without_quoting_it(tmp_path_factory, content):
    path = tmp_path_factory.mktemp("k") / "r1.key"
    path.write_bytes(content)
    os.chmod(path, 0o600)
    try:
        key = load_key(path)
    except KeystoreError as exc:
        assert str(path) in str(exc)
        if len(content) >= 4:
            assert content.decode("latin-1") not in str(exc)
        return
    assert len(key) == KEY_BYTES


def test_resolve_a_name_in_the_keystore_or_a_file_beside_the_config(tmp_path, monkeypatch):
    monkeypatch.setenv("MITOTIANI_KEYSTORE", str(tmp_path / "store"))
    new_key("r1")
    assert resolve_key("r1").path == tmp_path / "store" / "r1.key"
    new_key("lab", tmp_path / "cfg" / "keys")
    found = resolve_key("keys/lab.key", base=tmp_path / "cfg")
    assert found.path == tmp_path / "cfg" / "keys" / "lab.key"
    assert found.load() == load_key(found.path) and found.load().hex() not in repr(found) + str(found)
    with pytest.raises(KeystoreError, match=str(tmp_path / "store" / "nope.key")):
        resolve_key("nope")


def test_cli_new_and_list_show_names_and_fingerprints_never_keys(tmp_path, capsys):
    store = tmp_path / "keys"
    assert main(["keys", "new", "r1", "--keystore", str(store)]) == 0
    assert main(["keys", "new", "r2", "--keystore", str(store)]) == 0
    assert main(["keys", "new", "r1", "--keystore", str(store)]) == 2      # exists: refused
    capsys.readouterr()
    assert main(["keys", "list", "--keystore", str(store)]) == 0
    out = capsys.readouterr().out
    for name in ("r1", "r2"):
        key = load_key(store / f"{name}.key")
        assert name in out and fingerprint(key) in out and key.hex() not in out
    os.chmod(store / "r2.key", 0o644)
    assert main(["keys", "list", "--keystore", str(store)]) == 1
    assert "chmod 600" in capsys.readouterr().out
    assert [e.name for e in list_keys(store)] == ["r1", "r2"]
