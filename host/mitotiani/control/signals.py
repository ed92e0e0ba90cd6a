"""Functions of time carried together with their exact derivatives.

A formation's centre, orientation, scale or shape matrix is a `Signal`: calling it at t
gives ``(value, rate)``. Sums, products and time warps keep the derivative exact (product
and chain rules), so a reference velocity is never a finite difference.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

ArrayFn = Callable[[float], Any]


@dataclass(frozen=True, eq=False)
class Signal:
    """``value(t)`` and its derivative ``rate(t)``; both return arrays of the same shape."""

    value: ArrayFn
    rate: ArrayFn

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.value(t), dtype=float), np.asarray(self.rate(t), dtype=float)

    def __add__(self, other: Any) -> Signal:
        other = as_signal(other)
        return Signal(lambda t: np.add(self.value(t), other.value(t)),
                      lambda t: np.add(self.rate(t), other.rate(t)))

    __radd__ = __add__

    def __neg__(self) -> Signal:
        return Signal(lambda t: np.negative(self.value(t)), lambda t: np.negative(self.rate(t)))

    def __sub__(self, other: Any) -> Signal:
        return self + (-as_signal(other))

    def __rsub__(self, other: Any) -> Signal:
        return as_signal(other) + (-self)

    def __mul__(self, other: Any) -> Signal:
        """Element-wise (broadcasting) product: (f g)' = f' g + f g'."""
        other = as_signal(other)
        return Signal(lambda t: np.multiply(self.value(t), other.value(t)),
                      lambda t: np.add(np.multiply(self.rate(t), other.value(t)),
                                       np.multiply(self.value(t), other.rate(t))))

    __rmul__ = __mul__

    def after(self, warp: Signal) -> Signal:
        """Time warp f(g(t)), g scalar: (f∘g)'(t) = f'(g(t)) g'(t)."""
        return Signal(lambda t: self.value(warp.value(t)),
                      lambda t: np.multiply(self.rate(warp.value(t)), warp.rate(t)))


def as_signal(x: Any) -> Signal:
    """A Signal unchanged; a number or array as a constant Signal."""
    return x if isinstance(x, Signal) else constant(x)


def constant(c: Any) -> Signal:
    c = np.asarray(c, dtype=float)
    zero = np.zeros_like(c)
    return Signal(lambda t: c, lambda t: zero)


def linear(start: Any, rate: Any) -> Signal:
    """start + rate · t (e.g. a formation turning at a constant rate)."""
    start, rate = np.asarray(start, dtype=float), np.asarray(rate, dtype=float)
    return Signal(lambda t: start + rate * t, lambda t: rate)


def sinusoid(amplitude: Any, omega: float, phase: Any = 0.0, offset: Any = 0.0) -> Signal:
    """offset + amplitude · sin(ω t + phase); arrays broadcast for vector signals."""
    a, p, o = (np.asarray(x, dtype=float) for x in (amplitude, phase, offset))
    return Signal(lambda t: o + a * np.sin(omega * t + p),
                  lambda t: a * omega * np.cos(omega * t + p))


def circle(radius: float, omega: float, centre: Any = (0.0, 0.0), phase: float = 0.0) -> Signal:
    """A point moving on a circle in the plane: centre + r [cos(ωt + φ), sin(ωt + φ)]."""
    c = np.asarray(centre, dtype=float)
    return Signal(
        lambda t: c + radius * np.array([np.cos(omega * t + phase), np.sin(omega * t + phase)]),
        lambda t: radius * omega * np.array([-np.sin(omega * t + phase),
                                             np.cos(omega * t + phase)]))
