"""A simulated run with keyed robots drives them (each SIL firmware has its own key), and no
file of its results folder, nor anything it logged or printed, holds a key: raw, hex or
base64."""
from __future__ import annotations

import base64
import logging
import re
from importlib import resources

import pytest

from mitotiani.cli.main import main
from mitotiani.keys import fingerprint, load_key, new_key

pytest.importorskip("mitotiani_sim.session")


def _forms(key: bytes) -> list[bytes]:
    """The key as it could appear in a file: raw, hex either case, base64 at any alignment
    in a longer stream (the 12 characters of 9 whole bytes that every alignment has)."""
    forms = [key, key.hex().encode(), key.hex().upper().encode()]
    for cut in range(3):
        b64 = base64.b64encode(key[cut:cut + 9]).rstrip(b"=")
        forms += [b64, base64.urlsafe_b64encode(key[cut:cut + 9]).rstrip(b"=")]
    return forms


def test_a_keyed_simulated_run_writes_no_key_anywhere(tmp_path, monkeypatch, capsys, caplog):
    monkeypatch.setenv("MITOTIANI_KEYSTORE", str(tmp_path / "store"))
    text = (resources.files("mitotiani.data") / "paper.toml").read_text()
    for i in (1, 2, 3):
        new_key(f"r{i}")
    new_key("r4", tmp_path / "cfg" / "keys")               # a key file beside the config
    keyed = re.sub(r"^marker_id = (\d)$", lambda m: f'{m.group(0)}\nkey = "r{m.group(1)}"', text,
                   flags=re.MULTILINE).replace('key = "r4"', 'key = "keys/r4.key"')
    assert keyed.count("key = ") == 4
    cfg = tmp_path / "cfg" / "lab.toml"
    cfg.write_text(keyed)
    out = tmp_path / "out"
    with caplog.at_level(logging.DEBUG):
        code = main(["-v", "sim", "--config", str(cfg), "--out", str(out), "--fast",
                     "--duration", "12", "--seeds", "1", "--only", "full", "--quiet"])
    assert code == 0
    said = capsys.readouterr()
    keys = [load_key(tmp_path / "store" / f"r{i}.key") for i in (1, 2, 3)]
    keys.append(load_key(tmp_path / "cfg" / "keys" / "r4.key"))
    files = [p for p in out.rglob("*") if p.is_file()]
    assert any(p.name.endswith(".meta.json") for p in files) and (out / "config.toml").is_file()
    logged = "\n".join(r.getMessage() for r in caplog.records) + said.out + said.err
    for key in keys:
        for form in _forms(key):
            for p in files:
                assert form not in p.read_bytes(), f"a key's {form!r} form in {p}"
            assert form.decode("latin-1") not in logged
    meta = next(p for p in files if p.name.endswith(".meta.json")).read_text()
    assert '"r1"' in meta                     # the robots are named; only their keys are not
    assert fingerprint(keys[0]) in meta       # which key ran is recorded by its fingerprint


@pytest.mark.parametrize("prefix", [b"", b"a", b"ab", b"abc"])
def test_the_scan_finds_a_key_inside_a_longer_base64_stream(prefix):
    key = bytes(range(7, 23))
    for encode in (base64.b64encode, base64.urlsafe_b64encode):
        stream = encode(prefix + key + b"tail")
        assert any(form in stream for form in _forms(key))
