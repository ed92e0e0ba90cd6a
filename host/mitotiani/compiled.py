"""The one way Mitotiani compiles its inner loops (the control step, the simulator's plant
and contacts): numba's njit without the GIL, cached on disk where numba finds a writable
place (NUMBA_CACHE_DIR, the source's __pycache__, the user's cache directory). Where none
is (a read-only install and home) numba refuses to cache at import, so the loop is compiled
in memory on every start instead; without numba it runs interpreted (slowly, still right).

``fma(a, b, c)`` is a b + c rounded once, in compiled loops and interpreted alike (Python
3.11 has no math.fma): for matching numpy's loops that use the CPU's FMA instruction.
``wrap_angle(a)`` is mitotiani.vision.track.wrap of one angle, for the compiled loops of
the host and the simulator alike."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

try:
    from numba import njit, types
    from numba.extending import intrinsic, overload
except ImportError:          # pragma: no cover - numba is a dependency
    njit = None


_TWO_PI = 2 * math.pi


def compiled(f):
    """`f` as a compiled loop (see the module's docstring)."""
    if njit is None:         # pragma: no cover
        return f
    try:
        return njit(cache=True, nogil=True)(f)
    except RuntimeError:
        return njit(nogil=True)(f)


@compiled
def wrap_angle(a):
    """vision.track.wrap of one angle: pi - np.mod(pi - a, 2 pi), with -pi moved to pi;
    np.mod's remainder (numpy's npy_divmod) spelled out: fmod, then the divisor's sign."""
    r = np.fmod(math.pi - a, _TWO_PI)    # exact, whoever computes it
    if r != 0.0:                 # NaN included, as numpy's `if (mod)`
        if r < 0.0:
            r += _TWO_PI
    else:
        r = 0.0                  # copysign(0, 2 pi)
    out = math.pi - r
    return math.pi if out <= -math.pi else out


def fma(a: float, b: float, c: float) -> float:
    """a b + c rounded once (see the module's docstring)."""
    if not all(map(math.isfinite, (a, b, c))):
        return a * b + c           # infinities and NaN: no rounding to speak of
    return float(Fraction(a) * Fraction(b) + Fraction(c))


if njit is not None:
    @intrinsic
    def _llvm_fma(typingctx, a, b, c):
        def codegen(context, builder, signature, args):
            return builder.fma(*args)     # llvm.fma: one rounding, a libm call without FMA
        return types.float64(types.float64, types.float64, types.float64), codegen

    @overload(fma)
    def _fma_compiled(a, b, c):
        return lambda a, b, c: _llvm_fma(float(a), float(b), float(c))
