"""Flash a robot's ATmega328P through its bootloader with avrdude.

The board's USB serial adapter resets the MCU into the bootloader (Optiboot on an
Arduino Nano "new bootloader" or Uno: 115200 baud, STK500v1 protocol = `-c arduino`).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

BOOTLOADER_BAUD = 115200


class FlashError(RuntimeError):
    """Flashing is impossible or failed; the message says what to do."""


def avrdude_command(port: str, hex_file: Path, avrdude: str = "avrdude",
                    baud: int = BOOTLOADER_BAUD) -> list[str]:
    return [avrdude, "-c", "arduino", "-p", "m328p", "-P", port, "-b", str(baud),
            "-D", "-U", f"flash:w:{hex_file}:i"]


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


def flash(port: str, hex_file: Path, dry_run: bool = False) -> list[str]:
    """Write hex_file to the board on port; returns the avrdude command line."""
    hex_file = Path(hex_file)
    if not hex_file.is_file():
        raise FlashError(f"firmware image {hex_file} does not exist")
    check_port(port)
    cmd = avrdude_command(port, hex_file, find_avrdude())
    if dry_run:
        return cmd
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FlashError(f"avrdude failed (exit {proc.returncode}); is {port} the board's USB "
                         f"port and is nothing else holding it open?\n{proc.stderr.strip()}")
    return cmd
