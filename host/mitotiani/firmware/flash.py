"""Flash a robot's ATmega328P through its bootloader with avrdude, and write its id and MAC
key to its EEPROM (docs/keys.md).

The board's USB serial adapter resets the MCU into the bootloader (Optiboot on an
Arduino Nano "new bootloader" or Uno: 115200 baud, STK500v1 protocol = `-c arduino`).
The EEPROM image is an Intel HEX with only the id byte and the key (the layout of
firmware/targets/avr/eeprom.h): avrdude >= 7.1 pads a partly written EEPROM page with the
device's own bytes, so the boot count between them, the high half of every session nonce,
is kept and old sessions never come back.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from mitotiani.firmware.description import firmware_dir

BOOTLOADER_BAUD = 115200
EEPROM_BYTES = 1024                 # the ATmega328P's


class FlashError(RuntimeError):
    """Flashing is impossible or failed; the message says what to do."""


def avrdude_command(port: str, hex_file: Path, avrdude: str = "avrdude",
                    baud: int = BOOTLOADER_BAUD, eeprom_file: Path | str | None = None) -> list[str]:
    eeprom = [] if eeprom_file is None else ["-U", f"eeprom:w:{eeprom_file}:i"]
    return [avrdude, "-c", "arduino", "-p", "m328p", "-P", port, "-b", str(baud),
            "-D", "-U", f"flash:w:{hex_file}:i", *eeprom]


def eeprom_layout(header: Path | None = None) -> dict[str, int]:
    """EEPROM addresses the firmware reads, from eeprom.h's `const uint8_t kEepromX = N;`
    lines: {"robot_id": 0, "boots": 2, "key": 16} for the current layout."""
    path = Path(header) if header is not None else firmware_dir() / "targets" / "avr" / "eeprom.h"
    found = dict(re.findall(r"const\s+uint\w*\s+kEeprom(\w+)\s*=\s*(\d+)\s*;", path.read_text()))
    names = {"RobotId": "robot_id", "Boots": "boots", "Key": "key"}
    missing = sorted(set(names) - set(found))
    if missing:
        raise FlashError(f"{path} does not define {', '.join('kEeprom' + m for m in missing)}; "
                         "the EEPROM image needs the firmware's layout")
    return {names[k]: int(found[k]) for k in names}


def _record(address: int, kind: int, data: bytes) -> str:
    body = bytes([len(data), address >> 8, address & 0xFF, kind]) + data
    return f":{body.hex().upper()}{(-sum(body)) & 0xFF:02X}"


def eeprom_hex(robot_id: int, key: bytes, layout: dict[str, int] | None = None) -> str:
    """The Intel HEX avrdude writes to the EEPROM: the robot id byte and the 16-byte key,
    nothing else (the boot count between them stays the robot's)."""
    if not 0 <= robot_id <= 254:
        raise FlashError(f"robot id must be 0..254 (255 is an erased EEPROM byte), got {robot_id}")
    if len(key) != 16:
        raise FlashError(f"a robot key is 16 bytes, got {len(key)}")
    at = layout or eeprom_layout()
    if not (at["robot_id"] < EEPROM_BYTES and at["key"] + len(key) <= EEPROM_BYTES):
        raise FlashError(f"EEPROM layout {at} does not fit the ATmega328P's {EEPROM_BYTES} bytes")
    return "\n".join([_record(at["robot_id"], 0, bytes([robot_id])),
                      _record(at["key"], 0, bytes(key)), _record(0, 1, b"")]) + "\n"


def check_port(port: str) -> None:
    """A port given as a path must exist (COMn names on Windows and avrdude's net:host:port
    are left to avrdude)."""
    if not port:
        raise FlashError("no serial port given; pass the board's USB port, e.g. --port /dev/ttyUSB0")
    if sys.platform != "win32" and port.startswith("/") and not os.path.exists(port):
        raise FlashError(f"serial port {port} does not exist; plug the board in and check "
                         "`ls /dev/ttyUSB* /dev/ttyACM*` (the HC-05 link cannot flash)")


def find_avrdude() -> str:
    path = shutil.which(os.environ.get("AVRDUDE", "avrdude"))
    if not path:
        raise FlashError("avrdude not found on PATH; install it (Debian: apt install avrdude) "
                         "or set AVRDUDE to its path")
    return path


def check_flash_prerequisites(port: str) -> str:
    """What flashing needs outside the image, checked before any build: the port exists
    and avrdude is installed. Returns avrdude's path."""
    check_port(port)
    return find_avrdude()


def flash(port: str, hex_file: Path, dry_run: bool = False,
          eeprom: tuple[int, bytes] | None = None) -> list[str]:
    """Write hex_file to the board on port, and with `eeprom` = (robot id, key) those to its
    EEPROM; returns the avrdude command line. The key goes to avrdude in a 0600 file in a
    private temporary folder, removed afterwards; a dry run writes no file."""
    hex_file = Path(hex_file)
    if not hex_file.is_file():
        raise FlashError(f"firmware image {hex_file} does not exist")
    check_port(port)
    avrdude = find_avrdude()
    if eeprom is None:
        return _run(avrdude_command(port, hex_file, avrdude), port, dry_run, keyed=False)
    image = eeprom_hex(*eeprom)
    if dry_run:
        return avrdude_command(port, hex_file, avrdude, eeprom_file="<EEPROM image: robot id "
                               f"{eeprom[0]} and its key, a temporary 0600 file>")
    with tempfile.TemporaryDirectory(prefix="mitotiani-eeprom-") as folder:   # 0700
        path = Path(folder) / "eeprom.hex"
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(image)
        return _run(avrdude_command(port, hex_file, avrdude, eeprom_file=path), port, False, keyed=True)


def _run(cmd: list[str], port: str, dry_run: bool, keyed: bool) -> list[str]:
    if dry_run:
        return cmd
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        hint = (" If the flash was written but the EEPROM failed verification, the bootloader "
                "cannot write EEPROM (Arduino's Optiboot cannot): write it once with an ISP "
                "programmer, or use a bootloader that can (urboot, Optiboot with EEPROM support)."
                if keyed else "")
        said = proc.stderr.strip()
        if keyed:  # a verification mismatch prints the bytes it compared: key bytes
            said = re.sub(r"(device|input) 0x[0-9a-fA-F]+", r"\1 0x??", said)
        raise FlashError(f"avrdude failed (exit {proc.returncode}); is {port} the board's USB "
                         f"port and is nothing else holding it open?{hint}\n{said}")
    return cmd
