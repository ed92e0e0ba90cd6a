"""The command-link fuzzer (libFuzzer + ASan/UBSan), time-boxed: hostile bytes never
crash the firmware and never move a motor without a valid handshake and setpoint."""
import subprocess
from pathlib import Path

import mitotiani.protocol as proto
import pytest

from mitotiani.firmware import FirmwareBuildError
from mitotiani.firmware.unit_tests import build_fuzzer, find_clang

FUZZ_SECONDS = 15


@pytest.fixture(scope="module")
def fuzzer():
    try:
        clang = find_clang()
    except FirmwareBuildError as exc:
        pytest.skip(str(exc))
    return build_fuzzer(clang)


def _seed_corpus(path: Path) -> None:
    """Valid sessions to mutate from: libFuzzer will not guess a CRC by itself."""
    hello = proto.encode(proto.Hello(fingerprint=proto.FINGERPRINT))
    sp = proto.encode(proto.Setpoint(left=3.0, right=-2.0), 1)
    cfg = proto.encode(proto.Config(kp=0.1, ki=1.0, kd=0.0, kff=0.03, max_wheel_speed=10.0,
                                    max_wheel_accel=50.0, watchdog_ms=100, telemetry_hz=10))
    seeds = {
        "session": hello + sp * 4,
        "stop": hello + sp + proto.encode(proto.Stop()) + sp,
        "wrong_hello": proto.encode(proto.Hello(fingerprint=proto.FINGERPRINT ^ 1)) + sp,
        "config": hello + cfg + sp,
        "ping": proto.encode(proto.Ping(token=7)),
        "setpoint_only": sp * 3,
    }
    path.mkdir(parents=True, exist_ok=True)
    for name, data in seeds.items():
        (path / name).write_bytes(data)


def test_command_link_survives_fuzzing(fuzzer, tmp_path):
    corpus = tmp_path / "corpus"
    _seed_corpus(corpus)
    proc = subprocess.run([str(fuzzer), f"-max_total_time={FUZZ_SECONDS}", "-rss_limit_mb=1024",
                           f"-artifact_prefix={tmp_path}/", str(corpus)],
                          capture_output=True, text=True, timeout=FUZZ_SECONDS + 60)
    crashes = sorted(p.name for p in tmp_path.glob("crash-*"))
    assert proc.returncode == 0 and not crashes, proc.stderr[-6000:]
    assert "Done" in proc.stderr  # it really ran
