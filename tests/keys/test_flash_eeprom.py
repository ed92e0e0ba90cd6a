"""`mitotiani flash --key`: the EEPROM image (robot id and key where eeprom.h says, the boot
count left alone) in a 0600 temporary file that avrdude gets and that is gone afterwards;
loaded into the AVR image in simavr, the robot then answers to that id and that key only."""
from __future__ import annotations

import json
import os
import stat
import sys

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mitotiani.cli.main import main
from mitotiani.firmware.flash import eeprom_hex, eeprom_layout
from mitotiani.keys import load_key, new_key


def parse_hex(text: str) -> dict[int, int]:
    """address -> byte of an Intel HEX (data and EOF records), every checksum checked."""
    out: dict[int, int] = {}
    lines = text.splitlines()
    for line in lines:
        assert line.startswith(":")
        raw = bytes.fromhex(line[1:])
        assert sum(raw) & 0xFF == 0, f"bad checksum in {line}"
        n, addr, kind, data = raw[0], raw[1] << 8 | raw[2], raw[3], raw[4:-1]
        assert len(data) == n
        if kind == 1:
            assert line == lines[-1]
            return out
        assert kind == 0
        for i, b in enumerate(data):
            assert addr + i not in out
            out[addr + i] = b
    raise AssertionError("no end-of-file record")


@given(st.integers(0, 254), st.binary(min_size=16, max_size=16))
def test_the_image_holds_the_id_and_key_where_the_firmware_reads_them(robot_id, key):
    at = eeprom_layout()
    image = parse_hex(eeprom_hex(robot_id, key))
    assert image[at["robot_id"]] == robot_id
    assert bytes(image[at["key"] + i] for i in range(16)) == key
    assert set(image) == {at["robot_id"], *range(at["key"], at["key"] + 16)}   # boots untouched


@pytest.mark.parametrize("robot_id", [-1, 255, 256])
def test_an_id_the_eeprom_cannot_hold_is_refused(robot_id):
    from mitotiani.firmware import FlashError
    with pytest.raises(FlashError, match="0..254"):
        eeprom_hex(robot_id, bytes(16))


@pytest.fixture
def rig(tmp_path, monkeypatch):
    """A keystore with key r3, a port, an image, and an avrdude that records its arguments
    and the EEPROM file it was given (content and mode) while it exists."""
    monkeypatch.setenv("MITOTIANI_KEYSTORE", str(tmp_path / "store"))
    new_key("r3")
    port = tmp_path / "ttyUSB9"
    port.write_text("")
    image = tmp_path / "fw.hex"
    image.write_text(":00000001FF\n")
    bindir = tmp_path / "bin"
    bindir.mkdir()
    log = tmp_path / "avrdude.json"
    exe = bindir / "avrdude"
    exe.write_text(f"""#!{sys.executable}
import json, os, stat, sys
seen = {{"args": sys.argv[1:]}}
for a in sys.argv[1:]:
    if a.startswith("eeprom:w:"):
        path = a[len("eeprom:w:"):-2]
        seen.update(path=path, mode=stat.S_IMODE(os.stat(path).st_mode),
                    folder_mode=stat.S_IMODE(os.stat(os.path.dirname(path)).st_mode),
                    text=open(path).read())
json.dump(seen, open({str(log)!r}, "w"))
""")
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{bindir}{os.pathsep}{os.environ['PATH']}")
    return {"port": str(port), "hex": str(image), "log": log, "key": load_key(tmp_path / "store" / "r3.key")}


def _flash(rig, *extra) -> int:
    return main(["flash", "--port", rig["port"], "--hex", rig["hex"], *extra])


def test_flash_key_gives_avrdude_a_private_eeprom_image_and_removes_it(rig, capsys):
    assert _flash(rig, "--key", "r3", "--robot-id", "3") == 0
    seen = json.loads(rig["log"].read_text())
    assert seen["args"][-2:] == ["-U", f"eeprom:w:{seen['path']}:i"]
    assert seen["mode"] == 0o600 and seen["folder_mode"] == 0o700
    assert not os.path.exists(seen["path"]) and not os.path.exists(os.path.dirname(seen["path"]))
    image = parse_hex(seen["text"])
    assert image[0] == 3 and bytes(image[16 + i] for i in range(16)) == rig["key"]
    out = capsys.readouterr()
    assert rig["key"].hex() not in out.out + out.err and "r3" in out.out


def test_dry_run_prints_the_command_without_the_key_and_writes_nothing(rig, capsys):
    assert _flash(rig, "--key", "r3", "--robot-id", "3", "--dry-run") == 0
    out = capsys.readouterr().out
    assert "eeprom:w:" in out and "would write robot id 3" in out
    assert rig["key"].hex() not in out.lower() and not rig["log"].exists()


@pytest.mark.parametrize("args, says", [
    (["--key", "r3"], "--robot-id"),
    (["--key", "nope", "--robot-id", "3"], "nope.key"),
    (["--keystore", "/tmp", "--robot-id", "3"], "--key"),
])
def test_a_key_that_cannot_be_written_is_refused_before_avrdude_runs(rig, capsys, args, says):
    assert _flash(rig, *args) == 2
    assert says in capsys.readouterr().err and not rig["log"].exists()


def test_a_loose_key_file_is_refused_naming_the_chmod(rig, tmp_path, capsys):
    os.chmod(tmp_path / "store" / "r3.key", 0o644)
    assert _flash(rig, "--key", "r3", "--robot-id", "3") == 2
    assert f"chmod 600 {tmp_path / 'store' / 'r3.key'}" in capsys.readouterr().err


def test_the_pil_robot_loaded_with_the_image_answers_to_that_id_and_that_key_only(tmp_path):
    """simavr's own Intel HEX parser loads the file into the emulated EEPROM."""
    world_mod = pytest.importorskip("mitotiani_sim.world")
    from mitotiani.links import RobotLink
    from mitotiani.links.config_message import config_from_robot
    from mitotiani.links.errors import WrongKey
    from mitotiani.links.frame_auth import TEST_KEY
    from mitotiani.links.settings import LinkSettings
    from mitotiani.robot import load_robot

    key = bytes(range(100, 116))
    path = tmp_path / "eeprom.hex"
    path.write_text(eeprom_hex(9, key))
    cfg = config_from_robot(load_robot())
    try:
        world = world_mod.World([[0, 0, 0]], names=["p"], backend="pil", backend_options={"eeprom": path})
    except Exception as exc:  # noqa: BLE001 - no AVR toolchain or simavr here
        pytest.skip(f"PIL not available: {str(exc).splitlines()[0]}")
    with world:
        step = lambda: world.advance(0.01)  # noqa: E731
        for host_key, works in ((TEST_KEY, False), (key, True)):
            link = RobotLink(world.port_url(0), "p", clock=world.now, settings=LinkSettings.for_robot(),
                             key=host_key, key_source="the test's key")
            try:
                assert link.connect(step=step).robot_id == 9
                if works:
                    link.configure(cfg, step=step)
                    for _ in range(30):
                        link.send_setpoint(5.0, 5.0)
                        world.advance(1 / 30)
                        link.poll()
                    assert world.wheel_speeds()[0, 0] > 1.0
                else:
                    with pytest.raises(WrongKey):
                        link.configure(cfg, step=step)
            finally:
                link.close()
