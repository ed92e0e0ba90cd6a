"""Which stream decoder a protocol test runs against (a uniquely named module, as
protocol_support is, so that no other folder's helpers are picked up instead)."""
from __future__ import annotations

import os

import pytest

from mitotiani import protocol as P

# the run asked for pure Python (mitotiani.protocol reads the same variable)
PURE_PYTHON = os.environ.get("MITOTIANI_PURE_PYTHON", "") not in ("", "0")


def compiled_decoder_or_skip():
    """The compiled decoder; a test fails when it is missing, unless the run asked for pure
    Python (MITOTIANI_PURE_PYTHON=1), where it is skipped."""
    if P.CompiledStreamDecoder is not None:
        return P.CompiledStreamDecoder
    if PURE_PYTHON:
        pytest.skip("MITOTIANI_PURE_PYTHON is set: the compiled decoder is switched off")
    pytest.fail("mitotiani._protocol_ext is not built or is stale: rebuild it with "
                "`.venv/bin/pip install -e .` (it needs g++ and the Python headers)")
