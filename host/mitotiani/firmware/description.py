"""firmware/build.toml, the one description of the firmware's sources and flags (PlatformIO
reads the same file through firmware/platformio_build.py)."""
from __future__ import annotations

import os
import tomllib
from pathlib import Path

DESCRIPTION = "build.toml"
# What a build's output depends on: every source file and the description itself.
_INPUT_SUFFIXES = (".h", ".cpp", ".c", ".S", ".toml")


class FirmwareBuildError(RuntimeError):
    """The firmware could not be built (missing compiler, sources, or a budget exceeded)."""


def firmware_dir() -> Path:
    """The firmware source tree: $MITOTIANI_FIRMWARE_DIR, else the checkout's firmware/."""
    env = os.environ.get("MITOTIANI_FIRMWARE_DIR")
    path = Path(env) if env else Path(__file__).resolve().parents[3] / "firmware"
    if not (path / "core").is_dir():
        raise FirmwareBuildError(
            f"firmware sources not found at {path}; run from a Mitotiani checkout or set "
            "MITOTIANI_FIRMWARE_DIR to its firmware/ folder")
    return path


def section(name: str) -> dict:
    """One [section] of build.toml."""
    with open(firmware_dir() / DESCRIPTION, "rb") as f:
        return tomllib.load(f)[name]


def sources(name: str) -> list[Path]:
    """The files the section's source patterns match, pattern by pattern, each sorted."""
    root = firmware_dir()
    files: list[Path] = []
    for pattern in section(name)["sources"]:
        matched = sorted(root.glob(pattern))
        if not matched:
            raise FirmwareBuildError(f"{DESCRIPTION} [{name}]: {pattern!r} matches no file in {root}")
        files += matched
    return files


def inputs() -> list[Path]:
    """Every file a firmware build can read, for the cache key."""
    root = firmware_dir()
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix in _INPUT_SUFFIXES)
