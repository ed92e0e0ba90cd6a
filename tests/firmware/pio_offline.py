"""Build platformio.ini's `nano_offline` env without the PlatformIO registry (for
test_firmware_platformio.py: PlatformIO and the reference build make the same image).

PlatformIO runs every build through its `tool-scons` package, which it would download.
Here a project-local core dir gets that package made from the SCons wheel on PyPI
(`pip download scons==4.11.1`), and the env's platform is a local folder
(firmware/pio-offline-platform) whose builder calls the system avr-gcc. Users with
internet access do not need any of this: `pio run -e nano -t upload`.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from mitotiani.firmware.build import FirmwareBuildError, cache_dir, firmware_dir

SCONS_VERSION = "4.11.1"
# PlatformIO 6.x asks for tool-scons "~4.41101.0": SCons 4.11.1 in its version scheme.
SCONS_PACKAGE_VERSION = "4.41101.0"

_LAUNCHER = '''"""SCons launcher of the tool-scons package (made by the Mitotiani tests)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "scons-local"))
from SCons.Script import main

main()
'''


def scons_wheel(download_dir: Path) -> Path:
    """The SCons wheel, from download_dir or fetched from PyPI with pip."""
    download_dir.mkdir(parents=True, exist_ok=True)
    found = sorted(download_dir.glob(f"scons-{SCONS_VERSION}-*.whl"))
    if found:
        return found[0]
    proc = subprocess.run([sys.executable, "-m", "pip", "download", f"scons=={SCONS_VERSION}",
                           "--no-deps", "--only-binary=:all:", "-q", "-d", str(download_dir)],
                          capture_output=True, text=True)
    found = sorted(download_dir.glob(f"scons-{SCONS_VERSION}-*.whl"))
    if proc.returncode != 0 or not found:
        raise FirmwareBuildError(f"could not download the SCons {SCONS_VERSION} wheel from PyPI:\n"
                                 f"{proc.stderr.strip()[-2000:]}")
    return found[0]


def prepare_core_dir(core_dir: Path, wheel: Path) -> Path:
    """A PlatformIO core dir whose packages/tool-scons is the given SCons wheel."""
    pkg = core_dir / "packages" / "tool-scons"
    if (pkg / ".piopm").exists():
        return core_dir
    tmp = pkg.with_name("tool-scons.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    (tmp / "scons-local").mkdir(parents=True)
    with zipfile.ZipFile(wheel) as z:
        for name in z.namelist():
            if name.startswith("SCons/"):
                z.extract(name, tmp / "scons-local")
    (tmp / "scons.py").write_text(_LAUNCHER)
    (tmp / "package.json").write_text(json.dumps(
        {"name": "tool-scons", "version": SCONS_PACKAGE_VERSION,
         "description": f"SCons {SCONS_VERSION} from PyPI", "keywords": ["build tool"]}, indent=2))
    (tmp / ".piopm").write_text(json.dumps(
        {"type": "tool", "name": "tool-scons", "version": SCONS_PACKAGE_VERSION,
         "spec": {"owner": "platformio", "id": None, "name": "tool-scons", "requirements": None,
                  "uri": None}}))
    shutil.rmtree(pkg, ignore_errors=True)
    os.replace(tmp, pkg)
    return core_dir


def build_offline(env_name: str = "nano_offline") -> Path:
    """Run `pio run -e env_name` offline; returns the built firmware.hex."""
    pio = shutil.which("pio") or str(Path(sys.executable).with_name("pio"))
    if not Path(pio).exists():
        raise FirmwareBuildError("PlatformIO is not installed: pip install -e '.[firmware]'")
    repo = firmware_dir().parent
    work = cache_dir() / "pio"
    core = prepare_core_dir(work / "core", scons_wheel(work / "wheels"))
    build_dir = work / "build"
    # PlatformIO copies a file:// platform into the core dir once; drop that copy so
    # edits to firmware/pio-offline-platform are always picked up.
    for old in (core / "platforms").glob("mitotiani-avr-offline*"):
        shutil.rmtree(old, ignore_errors=True)
    env = dict(os.environ, PLATFORMIO_CORE_DIR=str(core), PLATFORMIO_BUILD_DIR=str(build_dir),
               PLATFORMIO_WORKSPACE_DIR=str(work / "workspace"),
               PLATFORMIO_NO_ANSI="1", PLATFORMIO_SETTING_ENABLE_TELEMETRY="No",
               PLATFORMIO_SETTING_CHECK_PLATFORMIO_INTERVAL="3650")
    proc = subprocess.run([pio, "run", "-d", str(repo), "-e", env_name], env=env,
                          capture_output=True, text=True, timeout=600)
    hexfile = build_dir / env_name / "firmware.hex"
    if proc.returncode != 0 or not hexfile.exists():
        raise FirmwareBuildError(f"pio run -e {env_name} failed:\n{proc.stdout[-4000:]}{proc.stderr[-2000:]}")
    return hexfile
