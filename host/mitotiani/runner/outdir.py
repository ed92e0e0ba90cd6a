"""The results folder of a job, made ready before anything moves: a folder that is a file,
lies below one, holds the config being run, or cannot be written is refused naming it; a
folder holding earlier results is refused unless the caller forces their replacement, so
that one folder never mixes the logs of two jobs."""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

# What a job writes (runner.suite); --force removes exactly these, nothing else.
RESULTS = ("config.toml", "versions.json", "logs", "table.md", "table.csv", "table_seeds.csv",
           "table_paired.csv", "table_twins.csv", "trajectories.png", "error_norm.png",
           "perturbation.png", "video.mp4")


class OutDirError(Exception):
    """A results folder that cannot be used; the message names it and the cause."""


def describe(exc: OSError, folder: Path | None = None) -> str:
    """An OSError as one line: the path (else the folder being written) and the operating
    system's reason. A write through an open file carries no file name."""
    if exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return f"writing to {folder or 'the results folder'}: {exc.strerror or exc}"


def probe_write(folder: Path) -> None:
    """Create and delete a file in `folder`: a read-only mount or a full disk shows now."""
    fd, name = tempfile.mkstemp(prefix=".write-test-", dir=folder)
    try:
        os.write(fd, b"x")
    finally:
        os.close(fd)
        os.unlink(name)


def _holds_config(out: Path, config: str | None) -> bool:
    try:
        return bool(config) and (out / "config.toml").is_file() \
            and os.path.samefile(config, out / "config.toml")
    except OSError:
        return False


def prepare_out(out: Path, config: str | None = None, force: bool = False) -> None:
    """Make `out` an empty, writable folder for a job run from the file `config`."""
    out = Path(out)
    for path in (out, *out.parents):
        if path.exists() and not path.is_dir():
            raise OutDirError(f"--out {out}: {path} is a file, not a folder")
    if _holds_config(out, config):
        raise OutDirError(f"--out {out} holds the config being run ({config}); write the "
                          "results to another folder")
    if out.is_dir():
        present = sorted(p.name for p in out.iterdir())
        if present and not force:
            shown = ", ".join(present[:4]) + (", ..." if len(present) > 4 else "")
            raise OutDirError(f"--out {out} is not empty ({shown}); give a new or empty folder, "
                              "or --force to replace the results in it")
        try:
            for name in RESULTS if present else ():
                path = out / name
                if path.is_dir() and not path.is_symlink():
                    shutil.rmtree(path)
                elif path.exists() or path.is_symlink():
                    path.unlink()
        except OSError as exc:
            raise OutDirError(f"--out {out}: cannot remove the old results: {describe(exc)}") \
                from exc
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe_write(out)
    except OSError as exc:
        raise OutDirError(f"--out {out}: cannot write there: {describe(exc)}") from exc
