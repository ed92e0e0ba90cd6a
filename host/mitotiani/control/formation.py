"""Time-varying formations: ξ_iD(t) = c(t) + M(t) o_i with exact velocities.

M(t) = s(t) R(θ(t)) in the plane (scale and orientation), s(t) I in any dimension d, or any
d×d matrix signal. ``reference(t)`` returns (ξ_D, ξ̇_D), both (n, d), vectorised over robots;
``compile()`` makes it one compiled call (reference_code.py), ``python_reference`` is the
formulas.
The paper's circle (DESIGN eq. 13–15) is ``paper_circle(n)``.
"""
from __future__ import annotations

import cmath
from typing import Any

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist, squareform

from mitotiani.control import signals
from mitotiani.control.errors import ConfigError
from mitotiani.control.signals import Signal, as_signal

# The paper's experiment (DESIGN §1): orbit of the virtual centre, circle radius, spin rate.
PAPER_CENTRE_RADIUS_M = 0.7
PAPER_CENTRE_RATE_RAD_S = 0.2
PAPER_RADIUS_M = 0.3
PAPER_ROTATION_RATE_RAD_S = 0.6


def _rotation(theta: float) -> tuple[np.ndarray, np.ndarray]:
    """R(θ) and dR/dθ."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]]), np.array([[-s, -c], [c, -s]])


class Formation:
    """n agents at offsets ``o_i`` (n, d) in a frame that moves with ``centre`` (d,),
    turns with ``orientation`` (scalar, d = 2 only) and grows with ``scale`` (scalar), or is
    transformed by an arbitrary ``transform`` (d, d) matrix signal instead of the last two.
    Numbers and arrays are accepted as constant signals.
    """

    def __init__(self, offsets: Any, centre: Any = None, orientation: Any = None,
                 scale: Any = None, transform: Any = None, key: str = "formation"):
        try:
            o = np.array(offsets, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{key}.offsets", "must be an n×d list of numbers") from None
        if o.ndim == 1:
            o = o[:, None]          # d = 1 given as a flat list
        if o.ndim != 2 or o.shape[0] < 1 or o.shape[1] < 1:
            raise ConfigError(f"{key}.offsets", f"must be an n×d array, got shape {o.shape}")
        if not np.all(np.isfinite(o)):
            raise ConfigError(f"{key}.offsets", "contains NaN or infinity")
        self.offsets = o
        self._compiled = None              # see compile()
        n, d = o.shape
        self.centre = as_signal(np.zeros(d) if centre is None else centre)
        self._expect(self.centre, (d,), f"{key}.centre")
        if transform is not None:
            if orientation is not None or scale is not None:
                raise ConfigError(f"{key}.transform", "give either transform or "
                                                      "orientation/scale, not both")
            self.transform = as_signal(transform)
            self._expect(self.transform, (d, d), f"{key}.transform")
            self.orientation = self.scale = None
        else:
            if orientation is not None and d != 2:
                raise ConfigError(f"{key}.orientation", f"a rotation angle needs d = 2, "
                                  f"the offsets have d = {d}; give a d×d transform instead")
            self.transform = None
            self.orientation = None if orientation is None else as_signal(orientation)
            self.scale = as_signal(1.0 if scale is None else scale)
            if self.orientation is not None:
                self._expect(self.orientation, (), f"{key}.orientation")
                self.complex_offsets = o[:, 0] + 1j * o[:, 1]
            self._expect(self.scale, (), f"{key}.scale")

    @staticmethod
    def _expect(sig: Signal, shape: tuple[int, ...], key: str) -> None:
        value, rate = sig(0.0)
        if value.shape != shape or rate.shape != shape:
            raise ConfigError(key, f"must have shape {shape} (value and rate), got "
                                   f"{value.shape} and {rate.shape}")

    @property
    def n(self) -> int:
        return self.offsets.shape[0]

    @property
    def d(self) -> int:
        return self.offsets.shape[1]

    def matrix(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """M(t) and Ṁ(t), each (d, d)."""
        if self.transform is not None:
            return self.transform(t)
        s, s_dot = self.scale(t)
        if self.orientation is None:
            eye = np.eye(self.d)
            return s * eye, s_dot * eye
        theta, theta_dot = self.orientation(t)
        rot, d_rot = _rotation(float(theta))
        return s * rot, s_dot * rot + s * theta_dot * d_rot

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(ξ_D, ξ̇_D) at time t, each (n, d): ξ_iD = c + M o_i, ξ̇_iD = ċ + Ṁ o_i; by one
        compiled call once ``compile`` has succeeded, else ``python_reference``."""
        if self._compiled is not None:
            return self._compiled(t)
        return self.python_reference(t)

    def compile(self) -> bool:
        """Evaluate ``reference`` by one compiled call from now on (control/reference_code.py;
        imports numba), the same values as ``python_reference``: bit for bit for scale and
        orientation, to the last bits of a d×d transform's sums. False, keeping the Python
        path, when a signal is not made of signals.py's kinds (a Signal of your own
        functions) or the two paths disagree at a trial time. It compiles the signals the
        formation holds now: assign new ones to a new Formation."""
        if self._compiled is None:
            from mitotiani.control.reference_code import CompiledReference, Unsupported
            try:
                fast = CompiledReference(self)
            except Unsupported:
                return False
            for t in (0.0, 1.7):           # a guard: never a faster but different reference
                want, got = self.python_reference(t), fast(t)
                if not all(np.allclose(g, w, rtol=1e-12, atol=1e-12, equal_nan=True)
                           for g, w in zip(got, want)):
                    return False
            self._compiled = fast
        return True

    def python_reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``reference`` by the signals' Python functions: the documented formulas, which
        the compiled path is held to (tests/control/test_control_reference.py)."""
        c, c_dot = self.centre(t)
        if self.orientation is not None:
            return self._planar_reference(t, c, c_dot)
        m, m_dot = self.matrix(t)
        return c + self.offsets @ m.T, c_dot + self.offsets @ m_dot.T

    def _planar_reference(self, t: float, c: np.ndarray, c_dot: np.ndarray):
        # The usual case (scale and rotation in the plane), per frame: in complex numbers
        # ξ = c + s e^{iθ} o and ξ̇ = ċ + (ṡ + i s θ̇) e^{iθ} o, a few operations on one
        # array instead of building R, dR/dθ and two matrix products.
        s, s_dot = (float(x) for x in self.scale(t))
        theta, theta_dot = (float(x) for x in self.orientation(t))
        turn = cmath.exp(1j * theta)   # scalars first: two array operations per output
        xi = (s * turn) * self.complex_offsets + complex(c[0], c[1])
        xi_dot = (complex(s_dot, s * theta_dot) * turn) * self.complex_offsets \
            + complex(c_dot[0], c_dot[1])
        # complex128 viewed as float64 pairs is (x, y) per row
        return xi.view(np.float64).reshape(-1, 2), xi_dot.view(np.float64).reshape(-1, 2)

    def matrices(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M and Ṁ at every time (T,), each (T, d, d)."""
        if self.transform is not None:
            return self.transform.sample(times)
        s, s_dot = (x.reshape(-1, 1, 1) for x in self.scale.sample(times))
        if self.orientation is None:
            eye = np.eye(self.d)
            return s * eye, s_dot * eye
        theta, theta_dot = (x.reshape(-1) for x in self.orientation.sample(times))
        c, sn = np.cos(theta), np.sin(theta)
        rot = np.stack([np.stack([c, -sn], -1), np.stack([sn, c], -1)], -2)
        d_rot = np.stack([np.stack([-sn, -c], -1), np.stack([c, -sn], -1)], -2)
        return s * rot, s_dot * rot + s * theta_dot.reshape(-1, 1, 1) * d_rot

    def references(self, times: Any) -> tuple[np.ndarray, np.ndarray]:
        """(ξ_D, ξ̇_D) at every time of ``times`` (T,), each (T, n, d), without a Python
        loop over time for the library's signals (any Signal works, more slowly)."""
        ts = np.asarray(times, dtype=float).reshape(-1)
        c, c_dot = (x.reshape(len(ts), 1, self.d) for x in self.centre.sample(ts))
        m, m_dot = self.matrices(ts)
        # (o M^T)_ni = Σ_j o_nj M_ij, per time
        return (c + np.einsum("nj,tij->tni", self.offsets, m),
                c_dot + np.einsum("nj,tij->tni", self.offsets, m_dot))


def evenly_spaced_angles(n: int) -> np.ndarray:
    """φ_i = 2π i / n (i = 0 … n−1; the paper's 2π(i−1)/n with 1-based i)."""
    return 2.0 * np.pi * np.arange(n) / n


def circle_formation(n: int, radius: Any, centre: Any = (0.0, 0.0),
                     orientation: Any = 0.0) -> Formation:
    """n agents evenly spaced on a circle of (possibly time-varying) ``radius``: with unit
    offsets the scale is the radius, so ṙ enters the velocity exactly as in eq. 14–15."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError("formation.n", f"needs an integer number of robots ≥ 1, got {n!r}")
    phi = evenly_spaced_angles(n)
    return Formation(np.column_stack([np.cos(phi), np.sin(phi)]), centre=centre,
                     orientation=orientation, scale=radius)


def paper_circle(n: int = 4, radius: float = PAPER_RADIUS_M,
                 centre_radius: float = PAPER_CENTRE_RADIUS_M,
                 centre_rate: float = PAPER_CENTRE_RATE_RAD_S,
                 rotation_rate: float = PAPER_ROTATION_RATE_RAD_S) -> Formation:
    """DESIGN eq. 13–15: x_c = 0.7 cos 0.2t, y_c = 0.7 sin 0.2t, r = 0.3, θ̇_f = 0.6, θ_f(0) = 0."""
    return circle_formation(n, radius, centre=signals.circle(centre_radius, centre_rate),
                            orientation=signals.linear(0.0, rotation_rate))


def closest_pair(points: np.ndarray) -> tuple[float, int, int]:
    """(distance, i, j) of the two closest rows of ``points`` (n, d), n ≥ 2."""
    n = points.shape[0]
    if n <= 256:
        dist = squareform(pdist(points))
        np.fill_diagonal(dist, np.inf)
        i, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
        return float(dist[i, j]), int(min(i, j)), int(max(i, j))
    dist, idx = cKDTree(points).query(points, k=2)
    i = int(np.argmin(dist[:, 1]))
    return float(dist[i, 1]), i, int(idx[i, 1])


# Sample times per chunk of a spacing check, so that (times x pairs x d) stays ~16 MB.
_CHUNK_VALUES = 2_000_000


def sample_times(horizon_s: float, dt_s: float, t0_s: float = 0.0) -> np.ndarray:
    """t0, t0 + dt, … up to t0 + horizon (included when it falls on the grid)."""
    return t0_s + np.arange(0.0, horizon_s + 0.5 * dt_s, dt_s)


def check_spacing(formation: Formation, min_distance: float, horizon_s: float = 60.0,
                  dt_s: float = 0.05, t0_s: float = 0.0, key: str = "formation") -> float:
    """Refuse a formation whose references come closer than ``min_distance`` at any sample
    time in [t0, t0 + horizon] (e.g. 2 × the robot body radius). Returns the closest
    distance seen. All sample times of a chunk at once; above 256 agents one time after
    another with a k-d tree (the pairs would not fit)."""
    if formation.n < 2:
        return float("inf")
    if not (np.isfinite(min_distance) and min_distance >= 0):
        raise ConfigError(f"{key}.min_distance", f"must be ≥ 0, got {min_distance!r}")
    if not (horizon_s >= 0 and dt_s > 0):
        raise ConfigError(key, f"need horizon ≥ 0 and dt > 0, got {horizon_s!r}, {dt_s!r}")
    times = sample_times(horizon_s, dt_s, t0_s)
    n, d = formation.n, formation.d
    first, second = np.triu_indices(n, k=1)
    per_chunk = max(1, _CHUNK_VALUES // (len(first) * d)) if n <= 256 else 64
    closest = float("inf")
    for start in range(0, len(times), per_chunk):
        ts = times[start:start + per_chunk]
        xi_d, _ = formation.references(ts)
        bad = ~np.isfinite(xi_d).all(axis=(1, 2))
        if bad.any():
            raise ConfigError(key, f"the reference is not finite at t = {ts[np.argmax(bad)]:.3f} s")
        if n <= 256:
            dist = np.linalg.norm(xi_d[:, first] - xi_d[:, second], axis=-1)    # (T, pairs)
            k = np.argmin(dist, axis=1)
            low, pi, pj = dist[np.arange(len(ts)), k], first[k], second[k]
        else:
            low, pi, pj = (np.array(col) for col in zip(*(closest_pair(x) for x in xi_d)))
        too_close = np.flatnonzero(low < min_distance)
        if too_close.size:
            k = too_close[0]
            raise ConfigError(key, f"robots {pi[k]} and {pj[k]} are {low[k]:.4g} m apart at "
                                   f"t = {ts[k]:.3f} s, closer than the minimum "
                                   f"{min_distance:.4g} m; spread the offsets or keep the "
                                   "scale larger")
        closest = min(closest, float(low.min()))
    return closest
