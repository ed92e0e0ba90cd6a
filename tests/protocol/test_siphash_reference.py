"""The host's MAC primitive (the siphash24 package) against SipHash-2-4's reference vectors:
the 64 of the reference code (key 00..0f, messages 00, 00 01, ...), which
firmware/tests/test_siphash.cpp checks the firmware's implementation against, and the
worked example of the paper (Aumasson & Bernstein 2012, appendix A)."""
import re
from pathlib import Path

import siphash24

KEY = bytes(range(16))
CPP_VECTORS = Path(__file__).resolve().parents[2] / "firmware" / "tests" / "test_siphash.cpp"


def tag(msg: bytes) -> int:
    return int.from_bytes(siphash24.siphash24(msg, key=KEY).digest(), "little")


def test_the_64_reference_vectors_shared_with_the_firmware_test():
    table = CPP_VECTORS.read_text(encoding="utf-8").split("kReference[64] = {", 1)[1].split("};", 1)[0]
    vectors = [int(h, 16) for h in re.findall(r"0x([0-9a-f]{16})ULL", table)]
    assert len(vectors) == 64
    assert [tag(bytes(range(n))) for n in range(64)] == vectors


def test_published_values():
    assert siphash24.siphash24(b"", key=KEY).digest() == bytes.fromhex("310e0edd47db6f72")  # vectors.h, first
    assert siphash24.siphash24(bytes(range(63)), key=KEY).digest() == bytes.fromhex("724506eb4c328a95")  # last
    assert tag(bytes(range(15))) == 0xA129CA6149BE45E5  # the paper's worked example
