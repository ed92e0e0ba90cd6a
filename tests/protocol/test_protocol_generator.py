"""The generator: committed files are fresh, --check names stale files, bad schemas are
refused with a message that names the message/field, and the fingerprint covers layouts."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from protocol_support import PROTOCOL_DIR, ROOT
from mitotiani import protocol as P

sys.path.insert(0, str(PROTOCOL_DIR))
from protogen.schema import SchemaError, load_schema  # noqa: E402

GENERATE = PROTOCOL_DIR / "generate.py"
SCHEMA_TEXT = (PROTOCOL_DIR / "schema.toml").read_text()


def test_committed_generated_files_are_fresh():
    res = subprocess.run([sys.executable, str(GENERATE), "--check"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_check_names_the_stale_files(tmp_path: Path):
    changed = SCHEMA_TEXT.replace('name = "ping"\nid = 8', 'name = "ping"\nid = 18')
    assert changed != SCHEMA_TEXT
    schema = tmp_path / "schema.toml"
    schema.write_text(changed)
    res = subprocess.run([sys.executable, str(GENERATE), "--check", "--schema", str(schema)],
                         capture_output=True, text=True)
    assert res.returncode == 1
    for stale in ["host/mitotiani/protocol.py", "firmware/generated/mitotiani_protocol.h", "protocol/vectors.json"]:
        assert stale in res.stderr


def _schema_with(tmp_path: Path, old: str, new: str) -> Path:
    assert old in SCHEMA_TEXT, old
    path = tmp_path / "schema.toml"
    path.write_text(SCHEMA_TEXT.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, expected", [
    ('name = "stop"\nid = 4', 'name = "stop"\nid = 3', "id 3 is already used by 'setpoint'"),
    ('name = "stop"\nid = 4', 'name = "setpoint"\nid = 4', "used twice"),
    ('type = "i16", unit = "rad/s", scale = 0.001, min = -32.0, max = 32.0, doc = "left',
     'type = "i16", unit = "rad/s", scale = 0.001, min = -40.0, max = 40.0, doc = "left',
     "setpoint.fields[0] left"),
    ('{ name = "token", type = "u32"', '{ name = "token", type = "u64"', "is not one of"),
    ('{ name = "watchdog_ms",     type = "u16", unit = "ms", min = 50, max = 5000',
     '{ name = "watchdog_ms",     type = "u8", unit = "ms", min = 50, max = 5000', "does not fit u8"),
    ('{ name = "result",      type = "u8", unit = "1", enum = "config_result"',
     '{ name = "result",      type = "u8", unit = "1", enum = "no_such_enum"', "not defined"),
    ("protocol_version = 1", "protocol_version = 16", "0..15"),
])
def test_bad_schema_is_refused_naming_the_problem(tmp_path: Path, old, new, expected):
    with pytest.raises(SchemaError, match=re.escape(expected)):
        load_schema(_schema_with(tmp_path, old, new))


def test_fingerprint_changes_with_layout_but_not_with_docs(tmp_path: Path):
    base = load_schema(PROTOCOL_DIR / "schema.toml").fingerprint
    assert base == P.FINGERPRINT
    doc_only = _schema_with(tmp_path, 'doc = "left wheel speed"', 'doc = "the left wheel speed"')
    assert load_schema(doc_only).fingerprint == base
    for old, new in [('scale = 0.001, min = -32.0, max = 32.0, doc = "left', 'scale = 0.002, min = -32.0, max = 32.0, doc = "left'),
                     ('{ name = "left",  type = "i16"', '{ name = "lft",  type = "i16"'),
                     ('name = "stop"\nid = 4', 'name = "stop"\nid = 14'),
                     ('min = 50, max = 5000', 'min = 50, max = 4000')]:
        assert load_schema(_schema_with(tmp_path, old, new)).fingerprint != base, new


def test_readme_keeps_prose_and_carries_tables():
    text = (ROOT / "protocol" / "README.md").read_text()
    assert f"0x{P.FINGERPRINT:08X}" in text
    for cls in P.MESSAGES:
        assert f"### `{cls.NAME}` (id {cls.MSG_ID}" in text
    head = text.split("<!-- BEGIN GENERATED")[0]
    assert "COBS" in head  # the hand-written part survives regeneration
