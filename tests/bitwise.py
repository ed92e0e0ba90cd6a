"""Bit-for-bit comparison of float results, for the tests that hold a compiled loop to the
numpy code it replaces."""
from __future__ import annotations

import numpy as np


def bits(a) -> bytes:
    """a's bytes with every NaN the same NaN: a NaN's sign bit is no value, and numpy's
    vectorised loops and libm's scalar ones (the compiled loops') set it differently (for
    cos(±inf), or for which of two NaN operands x86 passes on)."""
    a = np.asarray(a, float)
    return np.where(np.isnan(a), np.nan, a).tobytes()
