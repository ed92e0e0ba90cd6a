"""Build the PIL harness (harness.c on Debian's libsimavr) into a shared library, once per
version of its source, the firmware's pin map and the compiler flags; cached under
build/pil/ of the checkout. Concurrent builders never see a half-written file: each
build goes to a temporary name, then os.replace()."""
from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

from .pins import compile_defines, read_pin_map

HARNESS_SOURCE = Path(__file__).with_name("harness.c")
CFLAGS = ("-std=gnu11", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
          "-fvisibility=hidden")


class HarnessBuildError(RuntimeError):
    """The harness could not be built (missing compiler or libsimavr, or a compile error)."""


def cache_dir() -> Path:
    env = os.environ.get("MITOTIANI_BUILD_DIR")
    if env:
        path = Path(env) / "pil"
    else:
        repo = Path(__file__).resolve().parents[3]
        path = repo / "build" / "pil" if (repo / "pyproject.toml").exists() else \
            Path.home() / ".cache" / "mitotiani" / "pil"
    path.mkdir(parents=True, exist_ok=True)
    return path


def simavr_flags() -> list[str]:
    """Compile and link flags for libsimavr: pkg-config's, else Debian's default paths."""
    if shutil.which("pkg-config"):
        proc = subprocess.run(["pkg-config", "--cflags", "--libs", "simavr"], capture_output=True, text=True)
        if proc.returncode == 0:
            flags = shlex.split(proc.stdout)
            return flags + ([] if "-lelf" in flags else ["-lelf"])
    return ["-I/usr/include/simavr", "-lsimavr", "-lelf"]


def build_harness(compiler: str | None = None) -> Path:
    """The harness library for the current firmware pin map (built on first use)."""
    cc = compiler or os.environ.get("CC") or "gcc"
    if not shutil.which(cc):
        raise HarnessBuildError(f"C compiler {cc!r} not found; install gcc")
    if not Path("/usr/include/simavr/sim_avr.h").exists() and not shutil.which("pkg-config"):
        raise HarnessBuildError("libsimavr headers not found; install the Debian packages "
                                "libsimavr-dev and libelf-dev (scripts/apt-packages.txt)")
    defines = compile_defines(read_pin_map())
    libs = simavr_flags()
    h = hashlib.sha256(HARNESS_SOURCE.read_bytes())
    for part in (cc, *CFLAGS, *defines, *libs):
        h.update(part.encode() + b"\0")
    out = cache_dir() / f"libmitotiani_pil-{h.hexdigest()[:16]}.so"
    if out.exists():
        return out
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=out.stem, suffix=".tmp")
    os.close(fd)
    try:
        cmd = [cc, *CFLAGS, *defines, "-o", tmp, str(HARNESS_SOURCE), *libs]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise HarnessBuildError(f"building the PIL harness failed:\n{' '.join(cmd)}\n{proc.stderr}"
                                    "\n(needs the Debian packages libsimavr-dev and libelf-dev)")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out
