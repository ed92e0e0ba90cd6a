"""Build outputs cached by a hash of their inputs, shared by the firmware build (SIL
library, AVR images) and the simulator's PIL harness.

A cached output is named after the hash of every source and flag that made it, so a
change in any of them builds a new one and repeated calls are free. Concurrent builders
(pytest workers, several simulators) never see a half-written output: each build goes to
a temporary name next to it, then os.replace()."""
from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path
from collections.abc import Callable, Iterable


def cache_dir(name: str, repo: Path, *, env_is_dir: bool = False) -> Path:
    """$MITOTIANI_BUILD_DIR/<name> (the variable itself when env_is_dir), else
    build/<name> of the checkout `repo`, else ~/.cache/mitotiani/<name>; created."""
    env = os.environ.get("MITOTIANI_BUILD_DIR")
    if env:
        path = Path(env) if env_is_dir else Path(env) / name
    elif (repo / "pyproject.toml").exists():
        path = repo / "build" / name
    else:
        path = Path.home() / ".cache" / "mitotiani" / name
    path.mkdir(parents=True, exist_ok=True)
    return path


def source_hash(files: Iterable[Path], root: Path, *extra: str) -> str:
    """16 hex digits over each file's path relative to `root` and its bytes, then `extra`."""
    h = hashlib.sha256()
    for f in files:
        h.update(str(f.relative_to(root)).encode() + b"\0")
        h.update(f.read_bytes())
    for e in extra:
        h.update(e.encode() + b"\0")
    return h.hexdigest()[:16]


def build_once(out: Path, produce: Callable[[Path], None], *, directory: bool = False) -> Path:
    """`out` when it exists; else `produce(tmp)` writes a temporary file (or fills a
    temporary directory) next to it, which then becomes `out` atomically. When another
    process finished the same directory first, its output is kept."""
    if out.exists():
        return out
    if directory:
        tmp = tempfile.mkdtemp(dir=out.parent, prefix=out.name + ".", suffix=".tmp")
    else:
        fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=out.stem + ".", suffix=".tmp")
        os.close(fd)
    try:
        produce(Path(tmp))
        try:
            os.replace(tmp, out)
        except OSError:
            if not (directory and out.is_dir()):   # a non-empty directory cannot be replaced
                raise
    finally:
        if directory:
            shutil.rmtree(tmp, ignore_errors=True)
        elif os.path.exists(tmp):
            os.unlink(tmp)
    return out
