"""One fixed-point rounding rule on both sides (protocol/README.md: the value rounded to
float32, scaled in float32, rounded half away from zero): every setpoint the host can send,
each decimal literal at the field's resolution over its whole range and each half-step
midpoint between two of them, encodes to the same bytes in C++ (protocol/cpp/
encode_setpoints.cpp, through the generated encode()) and in Python."""
from __future__ import annotations

import subprocess
from decimal import Decimal

import pytest

from mitotiani import protocol as P
from protocol_support import CPP_DIR, STRICT, build, cpp_available


def setpoint_literals() -> list[str]:
    """Every multiple of half a step of setpoint.left in its range, as an exact decimal."""
    spec = P.Setpoint.FIELDS[0]
    halves = 2 * round(1 / spec.scale)  # half-steps per rad/s
    lo, hi = round(spec.min * halves), round(spec.max * halves)
    return [format(Decimal(k) / halves, "f") for k in range(lo, hi + 1)]


# A float32 setpoint whose float32 product with 1000 is 0.5 - 2**-25: adding 0.5f to it in
# float32 gives 1.0f, so "(int)(x + 0.5f)" would round it to 1; the rule says 0.
ROUNDING_TRAPS = ["0.000499999966", "-0.000499999966"]


def test_the_literals_are_every_step_and_every_midpoint():
    literals = setpoint_literals()
    assert len(literals) == 2 * 64_000 + 1
    assert literals[0] == "-32" and literals[-1] == "32" and "-16.3835" in literals and "0.0005" in literals


@pytest.mark.parametrize("compiler", ["g++", "clang++-14"])
def test_cpp_and_python_encode_every_setpoint_literal_alike(compiler):
    if not cpp_available(compiler):
        pytest.skip(f"{compiler} not installed (scripts/apt-packages.txt lists it)")
    exe = build([CPP_DIR / "encode_setpoints.cpp"], f"encode_setpoints_{compiler}", compiler, [*STRICT, "-O2"])
    literals = setpoint_literals() + ROUNDING_TRAPS
    res = subprocess.run([str(exe)], input="\n".join(literals) + "\n", capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    cpp = res.stdout.split()
    assert len(cpp) == len(literals)
    differ = []
    for literal, wire in zip(literals, cpp):
        v = float(literal)
        py = P.encode(P.Setpoint(left=v, right=-v)).hex()
        if py != wire:
            differ.append(f"{literal}: C++ {wire}, Python {py}")
    assert not differ, f"{len(differ)} of {len(literals)} literals differ, e.g. " + "; ".join(differ[:5])
    assert P.decode_frame(bytes.fromhex(cpp[-2])[:-1]).msg.left == 0.0  # the trap rounds to 0
