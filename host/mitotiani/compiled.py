"""The one way Mitotiani compiles its inner loops (the control step, the simulator's plant
and contacts): numba's njit without the GIL, cached on disk where numba finds a writable
place (NUMBA_CACHE_DIR, the source's __pycache__, the user's cache directory). Where none
is (a read-only install and home) numba refuses to cache at import, so the loop is compiled
in memory on every start instead; without numba it runs interpreted (slowly, still right)."""
from __future__ import annotations

try:
    from numba import njit
except ImportError:          # pragma: no cover - numba is a dependency
    njit = None


def compiled(f):
    """`f` as a compiled loop (see the module's docstring)."""
    if njit is None:         # pragma: no cover
        return f
    try:
        return njit(cache=True, nogil=True)(f)
    except RuntimeError:
        return njit(nogil=True)(f)
