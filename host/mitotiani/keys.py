"""Robot keys (docs/keys.md): the 128-bit MAC keys of authenticated frames, one file per key
in a keystore folder outside every run folder.

One file per key, not one file per keystore: making a key creates its file at once with
mode 0600 (O_EXCL: no window where it is readable, no rewrite that could lose the other
keys), one robot's key can be copied to another host alone, and a config's `key` names
one thing: a key in the keystore, or a key file. A key file is three lines of TOML:

    name = "r1"
    key = "<32 hex digits>"
    created = "2026-12-16T20:00:00Z"

Nothing here ever puts a key's bytes in a message: errors name the file, listings a
fingerprint (SHA-256 of the key, first 6 bytes), which does not give the key away.
"""
from __future__ import annotations

import hashlib
import os
import re
import secrets
import stat
import tomllib
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

KEY_BYTES = 16                      # SipHash-2-4's key (links/frame_auth.py checks it too)
KEYSTORE_ENV = "MITOTIANI_KEYSTORE"
SUFFIX = ".key"
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


class KeystoreError(ValueError):
    """A key cannot be made or read; the message names the file and what to do."""


def default_keystore() -> Path:
    """$MITOTIANI_KEYSTORE, else $XDG_CONFIG_HOME/mitotiani/keys, else ~/.config/mitotiani/keys."""
    if os.environ.get(KEYSTORE_ENV):
        return Path(os.environ[KEYSTORE_ENV]).expanduser()
    config = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(config).expanduser() / "mitotiani" / "keys"


def check_name(name: str) -> str:
    if not isinstance(name, str) or not _NAME.fullmatch(name) or name.endswith(SUFFIX):
        raise KeystoreError(f"key name {name!r} must be 1-64 letters, digits, '_', '.' or '-', "
                            f"starting with a letter or digit and not ending in {SUFFIX} "
                            "(e.g. the robot's name, r1)")
    return name


def key_file(name: str, keystore: Path | None = None) -> Path:
    return Path(keystore or default_keystore()) / f"{check_name(name)}{SUFFIX}"


def fingerprint(key: bytes) -> str:
    """A short, public name for a key: the first 6 bytes of its SHA-256, as ab12:cd34:ef56."""
    h = hashlib.sha256(b"mitotiani robot key\0" + bytes(key)).hexdigest()[:12]
    return ":".join(h[i:i + 4] for i in range(0, 12, 4))


def _make_folder(folder: Path) -> None:
    """The keystore folder and any parent it needs; the ones made here are 0700."""
    missing = []
    p = folder
    while not p.exists():
        missing.append(p)
        p = p.parent
    for p in reversed(missing):
        p.mkdir(mode=0o700)
        os.chmod(p, 0o700)            # mkdir's mode passes through the umask
    if not folder.is_dir():
        raise KeystoreError(f"keystore {folder} is not a folder; give --keystore a folder")


def new_key(name: str, keystore: Path | None = None, force: bool = False) -> Path:
    """Make a fresh key `name` with `secrets`, in a file of mode 0600; returns the file."""
    path = key_file(name, keystore)
    _make_folder(path.parent)
    key = secrets.token_bytes(KEY_BYTES)
    created = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    text = (f"# Mitotiani robot key: whoever reads it can drive the robots flashed with it.\n"
            f'name = "{name}"\nkey = "{key.hex()}"\ncreated = "{created}"\n')
    target = path if not force else path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise KeystoreError(f"key {name} already exists in {path}; robots flashed with it would "
                            "lose their link: pass --force to replace it") from None
    try:
        os.fchmod(fd, 0o600)          # the umask could only have removed bits; be explicit
        os.write(fd, text.encode())
    finally:
        os.close(fd)
    if force:
        os.replace(target, path)
    return path


def _check_private(path: Path) -> None:
    mode = stat.S_IMODE(path.stat().st_mode)
    if mode & 0o077:
        raise KeystoreError(f"key file {path} is readable or writable by others (mode "
                            f"{mode:04o}): anyone could drive the robot; run `chmod 600 {path}`")


def load_key(path: Path) -> bytes:
    """The key in a key file, once its mode is checked (0600 or stricter, as ssh asks)."""
    path = Path(path)
    if not path.is_file():
        raise KeystoreError(f"key file {path} does not exist; make it with "
                            f"`mitotiani keys new {path.stem}` (or fix the path)")
    _check_private(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        key = bytes.fromhex(data["key"])
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, TypeError, ValueError):
        # No detail: a parser's message could quote the file, i.e. the key.
        raise KeystoreError(f"key file {path} is not a Mitotiani key file (key = \"<{2 * KEY_BYTES} "
                            f"hex digits>\"); make a new one with `mitotiani keys new`") from None
    if len(key) != KEY_BYTES:
        raise KeystoreError(f"key file {path} holds {len(key)} bytes, a robot key is {KEY_BYTES}")
    return key


@dataclass(frozen=True)
class KeyEntry:
    name: str
    path: Path
    fingerprint: str | None         # None when the file cannot be read: see problem
    problem: str | None = None


def list_keys(keystore: Path | None = None) -> list[KeyEntry]:
    folder = Path(keystore or default_keystore())
    if not folder.is_dir():
        return []
    out = []
    for path in sorted(folder.glob(f"*{SUFFIX}")):
        try:
            out.append(KeyEntry(path.stem, path, fingerprint(load_key(path))))
        except KeystoreError as exc:
            out.append(KeyEntry(path.stem, path, None, str(exc)))
    return out


@dataclass(frozen=True)
class RobotKey:
    """Where a robot's key is: the config's `key` (or --key) resolved to one file. It holds
    no key bytes, so it can be printed, recorded and pickled; `load()` reads the key."""
    given: str                      # what the config said
    path: Path

    def load(self) -> bytes:
        return load_key(self.path)

    def __str__(self) -> str:
        return f"key {self.given} ({self.path})" if self.given != str(self.path) else f"key file {self.path}"


def resolve_key(value: str, base: Path | None = None, keystore: Path | None = None) -> RobotKey:
    """A key name (no '/' and no .key: a file of the keystore) or a key file (relative to
    `base`, the config's folder), checked readable now so that nothing moves without it."""
    if not isinstance(value, str) or not value or "\0" in value:
        raise KeystoreError(f"must be a key name of the keystore or a .key file, got {value!r}")
    if "/" in value or os.sep in value or value.endswith(SUFFIX):
        path = Path(value).expanduser()
        if not path.is_absolute() and base is not None:
            path = Path(base) / path
    else:
        path = key_file(value, keystore)
    found = RobotKey(value, path)
    found.load()
    return found
