"""A formation's signals as a program for reference_kernel.py: ``CompiledReference(f)(t)``
is ``f.python_reference(t)`` in one compiled call (~2 µs for a handful of robots, where
the signals' Python functions and numpy's small-array calls take ~13 µs).

Every signal built by signals.py compiles (constants, linear, sinusoid, circle and their
sums, differences, products and time warps by a scalar), each broadcast as numpy
broadcasts it; a Signal of other functions does not, nor a warp by a vector, and raises
Unsupported (Formation then keeps its Python path). Imports numba through the kernel."""
from __future__ import annotations

import functools
import math

import numpy as np

from mitotiani.compiled import fma, njit
from mitotiani.control import reference_kernel as K


class Unsupported(Exception):
    """The formation has a signal the program cannot express."""


@functools.cache
def numpy_fuses() -> bool:
    """Whether numpy's complex multiply (a Python complex by an array, as the planar
    reference does) rounds a_r b_r − a_i b_i once (its loops use FMA where the CPU has it),
    so that the kernel computes the same bits."""
    rng = np.random.default_rng(0)
    s = complex(*rng.uniform(-1.0, 1.0, 2))
    o = rng.uniform(-1.0, 1.0, (64, 2))
    got = (s * o.view(np.complex128).reshape(-1)).view(np.float64).reshape(-1, 2)
    fused = [(fma(s.real, x, -(s.imag * y)), fma(s.real, y, s.imag * x)) for x, y in o]
    return bool(np.array_equal(got, fused))


def _number(x) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise Unsupported(f"a parameter {x!r} that is not a plain number")
    return float(x)


class Program:
    """Rows, parameters and broadcast index maps (see reference_kernel's docstring)."""

    def __init__(self):
        self.rows: list[tuple[int, ...]] = []
        self.params: list[float] = []
        self.index: list[int] = []
        self.size, self.slots = 0, 1

    def _row(self, op: int, m: int, a: int = 0, b: int = 0, ia: int = 0, ib: int = 0,
             slot: int = 0, p: int = 0) -> int:
        out, self.size = self.size, self.size + m
        self.rows.append((op, out, m, a, b, ia, ib, slot, p))
        return out

    def _put(self, *arrays, shape: tuple[int, ...] = ()) -> int:
        """The arrays broadcast to ``shape``, one after another; where they start."""
        p = len(self.params)
        for x in arrays:
            self.params.extend(np.broadcast_to(np.asarray(x, dtype=float), shape).ravel())
        return p

    def _map(self, shape: tuple[int, ...], to: tuple[int, ...]) -> int:
        """For each element of the broadcast shape ``to``, the operand's element it reads."""
        p = len(self.index)
        self.index.extend(np.broadcast_to(np.arange(math.prod(shape)).reshape(shape),
                                          to).ravel().tolist())
        return p

    def emit(self, node: tuple | None, slot: int = 0) -> tuple[int, tuple[int, ...]]:
        """Rows for ``node`` evaluated at time register ``slot``: (first value, shape)."""
        if node is None:
            raise Unsupported("a signal made of its own functions")
        kind, *args = node
        if kind == "constant":
            (c,) = args
            return self._row(K.CONSTANT, c.size, slot=slot, p=self._put(c, shape=c.shape)), c.shape
        if kind == "linear":
            start, rate = args
            shape = np.broadcast_shapes(start.shape, rate.shape)
            p = self._put(start, rate, shape=shape)
            return self._row(K.LINEAR, math.prod(shape), slot=slot, p=p), shape
        if kind == "sinusoid":
            a, omega, phase, offset = args
            omega = _number(omega)
            shape = np.broadcast_shapes(a.shape, phase.shape, offset.shape)
            p = self._put(omega)
            self._put(phase, offset, a, a * omega, shape=shape)   # a ω as the rate computes it
            return self._row(K.SINUSOID, math.prod(shape), slot=slot, p=p), shape
        if kind == "circle":
            radius, omega, centre, phase, speed = args
            if np.broadcast_shapes(centre.shape, (2,)) != (2,):
                raise Unsupported(f"a circle about a centre of shape {centre.shape}")
            p = self._put([_number(x) for x in (radius, omega, phase, speed)], shape=(4,))
            self._put(centre, shape=(2,))
            return self._row(K.CIRCLE, 2, slot=slot, p=p), (2,)
        if kind in ("add", "mul"):
            (a, sa), (b, sb) = self.emit(args[0], slot), self.emit(args[1], slot)
            shape = np.broadcast_shapes(sa, sb)
            return self._row(K.ADD if kind == "add" else K.MUL, math.prod(shape), a, b,
                             self._map(sa, shape), self._map(sb, shape), slot), shape
        if kind == "neg":
            a, shape = self.emit(args[0], slot)
            return self._row(K.NEG, math.prod(shape), a, slot=slot), shape
        if kind == "after":
            b, warp_shape = self.emit(args[1], slot)
            if warp_shape != ():
                raise Unsupported(f"a time warp of shape {warp_shape}")
            inner, self.slots = self.slots, self.slots + 1
            self.rows.append((K.WARP, 0, 0, b, 0, 0, 0, inner, 0))
            a, shape = self.emit(args[0], inner)
            return self._row(K.AFTER, math.prod(shape), a, b, slot=slot), shape
        raise Unsupported(f"a signal of kind {kind!r}")

    def place(self, node: tuple | None, shape: tuple[int, ...]) -> int:
        at, got = self.emit(node)
        if got != shape:
            raise Unsupported(f"a signal of shape {got} where {shape} is needed")
        return at


class CompiledReference:
    """``(t) -> (ξ_D, ξ̇_D)``, each (n, d), for ``formation`` (a control.Formation) by one
    compiled call; raises Unsupported when a signal does not compile."""

    def __init__(self, formation):
        if njit is None:               # pragma: no cover - interpreted, it would be slower
            raise Unsupported("numba is not installed")
        prog, d = Program(), formation.d
        centre = prog.place(formation.centre.node, (d,))
        offsets = formation.offsets
        orient = 0
        if formation.transform is not None:
            kind, m = K.TRANSFORM, prog.place(formation.transform.node, (d, d))
        else:
            m = prog.place(formation.scale.node, ())
            kind = K.SCALE
            if formation.orientation is not None:
                kind, orient = K.PLANAR, prog.place(formation.orientation.node, ())
                # the very complex offsets the Python path multiplies, as (x, y) pairs
                offsets = formation.complex_offsets.view(np.float64).reshape(-1, 2)
        layout = (kind, prog.size, prog.slots, centre, m, orient, int(numpy_fuses()),
                  len(prog.rows))
        assert len(layout) == K.LAYOUT
        self.shape = (2, *offsets.shape)
        self._ints = np.array([*layout, *(x for row in prog.rows for x in row), *prog.index],
                              dtype=np.int64)
        self._floats = np.concatenate([prog.params, offsets.ravel()]).astype(np.float64)
        self._kernel = K.reference

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        out = np.empty(self.shape)
        self._kernel(float(t), self._ints, self._floats, out)
        return out[0], out[1]
