"""The compiled reference (Formation.compile: control/reference_code.py, reference_kernel.py)
against the signals' Python functions (Formation.python_reference): random trees of the
library's signals (constants, linear, sinusoid, circle; sums, differences, products with
broadcasting, time warps) as centre, scale, orientation or d×d transform, any d, random
offsets and times; bit for bit where the docs promise it (scale and orientation), and the
fallback to Python for signals of the user's own functions."""
from __future__ import annotations

import functools
import math
from fractions import Fraction

import numpy as np
import pytest
from numba import njit
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani.compiled import fma
from mitotiani.control import ConsensusController, Formation, paper_circle, signals, topology
from mitotiani.control.reference_code import CompiledReference, Unsupported
from mitotiani.control.step import ControlStep

num = st.floats(-3.0, 3.0, allow_nan=False)
times = st.floats(-60.0, 60.0, allow_nan=False)


def _array(shape):
    return st.lists(num, min_size=math.prod(shape), max_size=math.prod(shape)).map(
        lambda v: np.array(v).reshape(shape))


def _param(shape):
    """A number or an array of the signal's shape (each broadcasts)."""
    return num | _array(shape) if shape else num


@functools.cache      # one strategy per shape: building them is what costs
def _leaf(shape):
    # value and rate of the signal's shape, some parameters broadcast from numbers
    kinds = [_array(shape).map(signals.constant),
             st.builds(signals.linear, _param(shape), _array(shape)),
             st.builds(signals.sinusoid, _param(shape), num, _array(shape), _param(shape))]
    if shape == (2,):
        kinds.append(st.builds(lambda r, w, c, p: signals.circle(r, w, centre=c, phase=p),
                               num, num, _array((2,)) | num, num))
    return st.one_of(kinds)


@functools.cache
def _signal(shape, depth=3):
    if depth == 0:
        return _leaf(shape)
    sub, scalar = _signal(shape, depth - 1), _signal((), depth - 1)
    return st.one_of(
        _leaf(shape),
        st.tuples(sub, sub).map(lambda p: p[0] + p[1]),
        st.tuples(sub, sub).map(lambda p: p[0] - p[1]),
        st.tuples(scalar, sub).map(lambda p: p[0] * p[1]),        # broadcast: () × shape
        st.tuples(sub, sub).map(lambda p: p[0] * p[1]),
        st.tuples(sub, num).map(lambda p: p[1] - p[0]),           # a number on the left
        sub.map(lambda s: -s),
        st.tuples(sub, scalar).map(lambda p: p[0].after(p[1])))   # time warp


@st.composite
def formations(draw):
    kind = draw(st.sampled_from(["planar", "scale", "transform"]))
    d = 2 if kind == "planar" else draw(st.integers(1, 3))
    n = draw(st.integers(1, 6))
    offsets = draw(_array((n, d)))
    centre = draw(_signal((d,)))
    if kind == "planar":
        return Formation(offsets, centre=centre, orientation=draw(_signal(())),
                         scale=draw(_signal(())))
    if kind == "scale":
        return Formation(offsets, centre=centre, scale=draw(_signal(())))
    return Formation(offsets, centre=centre, transform=draw(_signal((d, d), depth=2)))


def _close(got, want, scale):
    # relative to the size of the terms summed: a sum that nearly cancels keeps their error
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * scale)


@settings(max_examples=300, deadline=None)
@given(formations(), st.lists(times, min_size=1, max_size=4))
def test_the_compiled_reference_is_the_python_reference(formation, ts):
    fast = CompiledReference(formation)         # every library signal compiles
    for t in ts:
        want = formation.python_reference(t)
        got = fast(t)
        assert all(g.shape == w.shape == (formation.n, formation.d) for g, w in zip(got, want))
        if not all(np.isfinite(w).all() for w in want):
            continue                            # overflowed products: nothing to compare
        terms = 1.0 + max(np.abs(w).max() for w in want) * (1.0 + np.abs(formation.offsets).sum())
        for g, w in zip(got, want):
            _close(g, w, terms)
            if formation.transform is None:     # scale and orientation: the same bits
                np.testing.assert_array_equal(g, w)


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 40), times)
def test_the_paper_circle_compiles_and_keeps_every_bit(n, t):
    formation = paper_circle(n)
    assert formation.compile()
    for got, want in zip(formation.reference(t), formation.python_reference(t)):
        np.testing.assert_array_equal(got, want)


def test_a_signal_of_its_own_functions_keeps_the_python_path():
    eight = signals.Signal(lambda t: [np.sin(0.2 * t), np.sin(0.4 * t) / 2],
                           lambda t: [0.2 * np.cos(0.2 * t), 0.2 * np.cos(0.4 * t)])
    formation = Formation([[0.0, 0.0], [0.5, 0.0]], centre=eight + signals.linear(0.0, 1.0),
                          orientation=0.3)
    with pytest.raises(Unsupported):
        CompiledReference(formation)
    assert not formation.compile()
    for got, want in zip(formation.reference(3.0), formation.python_reference(3.0)):
        np.testing.assert_array_equal(got, want)


def test_a_vector_time_warp_keeps_the_python_path():
    warp = signals.linear([0.0], [2.0])        # shape (1,): numpy's broadcasting, not a time
    formation = Formation([[1.0]], centre=signals.sinusoid(1.0, 1.0).after(warp))
    assert not formation.compile()
    assert formation.reference(0.5)[1].shape == (1, 1)


def test_the_control_step_compiles_its_formation():
    formation = paper_circle(4)
    controller = ConsensusController(formation, topology.ring(4), 0.25)
    ControlStep(controller)
    assert formation._compiled is not None


_fma_compiled = njit(lambda x, y, z: fma(x, y, z))
wide = st.floats(-1e10, 1e10)


@settings(max_examples=300, deadline=None)
@given(wide, wide, wide)
def test_fma_rounds_once_compiled_and_interpreted(a, b, c):
    exact = float(Fraction(a) * Fraction(b) + Fraction(c))
    assert fma(a, b, c) == exact
    assert _fma_compiled(a, b, c) == exact
