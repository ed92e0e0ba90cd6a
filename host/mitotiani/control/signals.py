"""Functions of time carried together with their exact derivatives.

A formation's centre, orientation, scale or shape matrix is a `Signal`: calling it at t
gives ``(value, rate)``. Sums, products and time warps keep the derivative exact (product
and chain rules), so a reference velocity is never a finite difference.

``sample(times)`` evaluates at many times at once, (T, *shape) each: the signals built here
carry a vectorised form (``many``); a Signal made from any other pair of functions of a
scalar t is sampled one time after another, so user signals need not handle arrays.

``node`` describes the signals built here (kind and parameters, a tree for sums, products
and warps) so that reference_code.py can compile them into the formation's reference; a
Signal from any other functions has none and is evaluated by its functions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any
from collections.abc import Callable

import numpy as np

ArrayFn = Callable[[float], Any]
# times (T,) -> (values (T, *shape), rates (T, *shape))
ManyFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def _align(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two (T, *shape) samples broadcast per time as their single values would be."""
    nd = max(a.ndim, b.ndim)
    lift = lambda x: x.reshape(x.shape[:1] + (1,) * (nd - x.ndim) + x.shape[1:])  # noqa: E731
    return lift(a), lift(b)


@dataclass(frozen=True, eq=False)
class Signal:
    """``value(t)`` and its derivative ``rate(t)``; both return arrays of the same shape.
    ``many``, when given, does the same for an array of times (see ``sample``)."""

    value: ArrayFn
    rate: ArrayFn
    many: ManyFn | None = None
    node: tuple | None = None     # (kind, parameters or operands...), see the module

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.value(t), dtype=float), np.asarray(self.rate(t), dtype=float)

    def sample(self, times: Any) -> tuple[np.ndarray, np.ndarray]:
        """(values, rates) at every time of ``times`` (T,), each (T, *shape)."""
        ts = np.asarray(times, dtype=float).reshape(-1)
        if self.many is not None:
            return self.many(ts)
        pairs = [self(float(t)) for t in ts]
        if not pairs:
            v, r = self(0.0)
            return np.empty((0,) + v.shape), np.empty((0,) + r.shape)
        return np.stack([v for v, _ in pairs]), np.stack([r for _, r in pairs])

    def _both(self, other: Signal, op: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
                                               tuple[np.ndarray, np.ndarray]]) -> ManyFn | None:
        # Vectorised only when both sides are; otherwise `sample` loops over time.
        if self.many is None or other.many is None:
            return None

        def many(ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            (av, ar), (bv, br) = self.many(ts), other.many(ts)
            av, bv = _align(av, bv)
            ar, br = _align(ar, br)
            av, ar = _align(av, ar)
            bv, br = _align(bv, br)
            return op(av, ar, bv, br)
        return many

    def _node(self, kind: str, *others: Signal) -> tuple | None:
        nodes = (self.node, *(o.node for o in others))
        return None if any(x is None for x in nodes) else (kind, *nodes)

    def __add__(self, other: Any) -> Signal:
        other = as_signal(other)
        return Signal(lambda t: np.add(self.value(t), other.value(t)),
                      lambda t: np.add(self.rate(t), other.rate(t)),
                      self._both(other, lambda av, ar, bv, br: (av + bv, ar + br)),
                      self._node("add", other))

    __radd__ = __add__

    def __neg__(self) -> Signal:
        many = None if self.many is None else (
            lambda ts: tuple(np.negative(x) for x in self.many(ts)))
        return Signal(lambda t: np.negative(self.value(t)), lambda t: np.negative(self.rate(t)),
                      many, self._node("neg"))

    def __sub__(self, other: Any) -> Signal:
        return self + (-as_signal(other))

    def __rsub__(self, other: Any) -> Signal:
        return as_signal(other) + (-self)

    def __mul__(self, other: Any) -> Signal:
        """Element-wise (broadcasting) product: (f g)' = f' g + f g'."""
        other = as_signal(other)
        return Signal(lambda t: np.multiply(self.value(t), other.value(t)),
                      lambda t: np.add(np.multiply(self.rate(t), other.value(t)),
                                       np.multiply(self.value(t), other.rate(t))),
                      self._both(other, lambda av, ar, bv, br: (av * bv, ar * bv + av * br)),
                      self._node("mul", other))

    __rmul__ = __mul__

    def after(self, warp: Signal) -> Signal:
        """Time warp f(g(t)), g scalar: (f∘g)'(t) = f'(g(t)) g'(t)."""
        many = None
        if self.many is not None and warp.many is not None:
            def many(ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                g, g_dot = warp.many(ts)
                v, r = self.many(np.asarray(g, float).reshape(-1))
                r, g_dot = _align(r, np.asarray(g_dot, float).reshape(-1))
                return v, r * g_dot
        return Signal(lambda t: self.value(warp.value(t)),
                      lambda t: np.multiply(self.rate(warp.value(t)), warp.rate(t)), many,
                      self._node("after", warp))


def as_signal(x: Any) -> Signal:
    """A Signal unchanged; a number or array as a constant Signal."""
    return x if isinstance(x, Signal) else constant(x)


def constant(c: Any) -> Signal:
    c = np.asarray(c, dtype=float)
    zero = np.zeros_like(c)
    return Signal(lambda t: c, lambda t: zero,
                  lambda ts: (np.broadcast_to(c, ts.shape + c.shape),
                              np.broadcast_to(zero, ts.shape + c.shape)),
                  ("constant", c))


def linear(start: Any, rate: Any) -> Signal:
    """start + rate · t (e.g. a formation turning at a constant rate)."""
    start, rate = np.asarray(start, dtype=float), np.asarray(rate, dtype=float)
    shape = np.broadcast_shapes(start.shape, rate.shape)
    col = lambda ts: ts.reshape(ts.shape + (1,) * len(shape))  # noqa: E731
    if shape == ():   # a scalar (an angle): plain floats, numpy's scalar calls cost µs
        start_f, rate_f = float(start), float(rate)
        value = lambda t: start_f + rate_f * t  # noqa: E731
    else:
        value = lambda t: start + rate * t  # noqa: E731
    return Signal(value, lambda t: rate,
                  lambda ts: (start + rate * col(ts),
                              np.broadcast_to(rate, ts.shape + shape)),
                  ("linear", start, rate))


def sinusoid(amplitude: Any, omega: float, phase: Any = 0.0, offset: Any = 0.0) -> Signal:
    """offset + amplitude · sin(ω t + phase); arrays broadcast for vector signals."""
    a, p, o = (np.asarray(x, dtype=float) for x in (amplitude, phase, offset))
    shape = np.broadcast_shapes(a.shape, p.shape, o.shape)
    col = lambda ts: ts.reshape(ts.shape + (1,) * len(shape))  # noqa: E731
    return Signal(lambda t: o + a * np.sin(omega * t + p),
                  lambda t: a * omega * np.cos(omega * t + p),
                  lambda ts: (np.broadcast_to(o + a * np.sin(omega * col(ts) + p), ts.shape + shape),
                              np.broadcast_to(a * omega * np.cos(omega * col(ts) + p),
                                              ts.shape + shape)),
                  ("sinusoid", a, omega, p, o))


def circle(radius: float, omega: float, centre: Any = (0.0, 0.0), phase: float = 0.0) -> Signal:
    """A point moving on a circle in the plane: centre + r [cos(ωt + φ), sin(ωt + φ)]."""
    c = np.asarray(centre, dtype=float)

    def many(ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = omega * ts + phase
        cs, sn = np.cos(a), np.sin(a)
        return (c + radius * np.stack([cs, sn], axis=-1),
                radius * omega * np.stack([-sn, cs], axis=-1))
    # One time at a time with the math module: per frame, numpy's scalar calls cost more.
    speed = radius * omega
    return Signal(
        lambda t: c + np.array((radius * math.cos(omega * t + phase),
                                radius * math.sin(omega * t + phase))),
        lambda t: np.array((-speed * math.sin(omega * t + phase),
                            speed * math.cos(omega * t + phase))), many,
        ("circle", radius, omega, c, phase, speed))
