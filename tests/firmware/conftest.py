import shutil
from pathlib import Path

import pytest

from mitotiani.firmware import build_sil

from sil_robot import load

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def sil_lib():
    return load(build_sil())


@pytest.fixture(scope="session")
def cmake_build_dir():
    """The host CMake build (unit tests), configured and built once per session."""
    if not shutil.which("cmake"):
        pytest.skip("cmake is not installed (scripts/apt-packages.txt lists it)")
    import subprocess
    build = REPO / "build" / "firmware" / "cmake"
    build.mkdir(parents=True, exist_ok=True)
    subprocess.run(["cmake", "-S", str(REPO / "firmware"), "-B", str(build),
                    "-DCMAKE_BUILD_TYPE=RelWithDebInfo"], check=True, capture_output=True)
    proc = subprocess.run(["cmake", "--build", str(build), "-j2"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    return build
