"""A formation's reference ξ_D, ξ̇_D at t as one compiled call (numba, as step_kernel.py):
the signals run as the small program reference_code.py makes of them, then ξ_iD = c + M o_i
and ξ̇_iD = ċ + Ṁ o_i robot by robot. Each operation is the one the Python formulas
(signals.py, Formation.python_reference) perform, in the same order, so the planar and the
scale-only references are theirs bit for bit; a d×d transform sums its products in its own
order (the last bits may differ from numpy's matrix product).

A program row is (op, out, size, a, b, ia, ib, slot, p): the result goes to the scratch
values [out, out + size); a and b are the operands' first values, ia and ib where their
broadcast index maps start in ``index``, slot the time register leaves read (0 is t; a time
warp fills another), p where the leaf's parameters start in ``params`` (a float array
that ends with the offsets)."""
from __future__ import annotations

import math

import numpy as np

from mitotiani.compiled import compiled, fma

CONSTANT, LINEAR, SINUSOID, CIRCLE, ADD, NEG, MUL, AFTER, WARP = range(9)
PLANAR, SCALE, TRANSFORM = range(3)
# layout: (kind, scratch size, time slots, centre, scale or transform, orientation, fused,
# program rows): where each starts among the scratch values
LAYOUT = 8


@compiled
def signals(t, code, index, params, size, slots):
    """(values, rates) of every node of the program at time t, each (size,)."""
    val, rate, times = np.empty(size), np.empty(size), np.empty(slots)
    times[0] = t
    for r in range(code.shape[0]):
        op, out, m, a, b = code[r, 0], code[r, 1], code[r, 2], code[r, 3], code[r, 4]
        ia, ib, slot, p = code[r, 5], code[r, 6], code[r, 7], code[r, 8]
        tt = times[slot]
        if op == CONSTANT:
            for k in range(m):
                val[out + k], rate[out + k] = params[p + k], 0.0
        elif op == LINEAR:            # start + rate t
            for k in range(m):
                val[out + k] = params[p + k] + params[p + m + k] * tt
                rate[out + k] = params[p + m + k]
        elif op == SINUSOID:          # o + a sin(ωt + φ), (a ω) cos(ωt + φ)
            w = params[p]
            for k in range(m):
                arg = w * tt + params[p + 1 + k]
                val[out + k] = params[p + 1 + m + k] + params[p + 1 + 2 * m + k] * math.sin(arg)
                rate[out + k] = params[p + 1 + 3 * m + k] * math.cos(arg)
        elif op == CIRCLE:            # c + r (cos, sin)(ωt + φ), speed = r ω
            arg = params[p + 1] * tt + params[p + 2]
            cs, sn = math.cos(arg), math.sin(arg)
            val[out], val[out + 1] = params[p + 4] + params[p] * cs, params[p + 5] + params[p] * sn
            rate[out], rate[out + 1] = -params[p + 3] * sn, params[p + 3] * cs
        elif op == ADD:
            for k in range(m):
                i, j = a + index[ia + k], b + index[ib + k]
                val[out + k], rate[out + k] = val[i] + val[j], rate[i] + rate[j]
        elif op == NEG:
            for k in range(m):
                val[out + k], rate[out + k] = -val[a + k], -rate[a + k]
        elif op == MUL:               # (f g)' = f' g + f g'
            for k in range(m):
                i, j = a + index[ia + k], b + index[ib + k]
                val[out + k] = val[i] * val[j]
                rate[out + k] = rate[i] * val[j] + val[i] * rate[j]
        elif op == WARP:              # the warp g(t) becomes the time of f's leaves
            times[slot] = val[a]
        else:                         # AFTER: f(g(t)), f'(g(t)) g'(t)
            for k in range(m):
                val[out + k], rate[out + k] = val[a + k], rate[a + k] * rate[b]
    return val, rate


@compiled
def _times(ar, ai, br, bi, fused):
    """(a_r + i a_i)(b_r + i b_i) as numpy's complex multiply computes it: fused (one
    rounding of a_r b_r − a_i b_i after a_i b_i) where numpy's loop uses FMA."""
    if fused:
        return fma(ar, br, -(ai * bi)), fma(ar, bi, ai * br)
    return ar * br - ai * bi, ar * bi + ai * br


@compiled
def reference(t, ints, floats, out):
    """out (2, n, d) ← ξ_D = c + M o_i and ξ̇_D = ċ + Ṁ o_i at t. ``ints`` is the layout
    (LAYOUT values), the program's rows and its index maps; ``floats`` the parameters,
    then the offsets (n, d): two arrays, as each argument costs the call ~0.1 µs."""
    kind, size, slots, c = ints[0], ints[1], ints[2], ints[3]
    m, th, fused, rows = ints[4], ints[5], ints[6] != 0, ints[7]
    code = ints[LAYOUT:LAYOUT + 9 * rows].reshape((rows, 9))
    index = ints[LAYOUT + 9 * rows:]
    n, d = out.shape[1], out.shape[2]
    offsets = floats[floats.shape[0] - n * d:].reshape((n, d))
    val, rate = signals(t, code, index, floats, size, slots)
    xi_d, xi_d_dot = out[0], out[1]
    if kind == PLANAR:
        # As Formation.python_reference: turn = cmath.exp(iθ), s·turn and (ṡ + i s θ̇)·turn
        # as Python's complex products, then numpy's complex product with each offset.
        tr, ti = math.cos(val[th]), math.sin(val[th] + 0.0)
        s, s_dot, spin = val[m], rate[m], val[m] * rate[th]
        ar, ai = s * tr - 0.0 * ti, s * ti + 0.0 * tr
        br, bi = s_dot * tr - spin * ti, s_dot * ti + spin * tr
        for i in range(n):
            x, y = _times(ar, ai, offsets[i, 0], offsets[i, 1], fused)
            xi_d[i, 0], xi_d[i, 1] = x + val[c], y + val[c + 1]
            x, y = _times(br, bi, offsets[i, 0], offsets[i, 1], fused)
            xi_d_dot[i, 0], xi_d_dot[i, 1] = x + rate[c], y + rate[c + 1]
    elif kind == SCALE:               # M = s I: the matrix product's only non-zero term
        for i in range(n):
            for k in range(d):
                xi_d[i, k] = val[c + k] + offsets[i, k] * val[m]
                xi_d_dot[i, k] = rate[c + k] + offsets[i, k] * rate[m]
    else:                             # M (d, d) row-major: Σ_j o_ij M_kj
        for i in range(n):
            for k in range(d):
                x, v = 0.0, 0.0
                for j in range(d):
                    x += offsets[i, j] * val[m + k * d + j]
                    v += offsets[i, j] * rate[m + k * d + j]
                xi_d[i, k], xi_d_dot[i, k] = val[c + k] + x, rate[c + k] + v
