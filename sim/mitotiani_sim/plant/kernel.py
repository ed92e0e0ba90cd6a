"""The plant period — motors, body kinematics, encoder edges — as compiled loops.

The one plant implementation the simulator runs: plain loops compiled by numba (for the
paper's four robots a period costs a few microseconds; vectorised numpy needed ~20x
longer at 4 robots and ~10x at 1,000). Without numba the same functions run interpreted,
slowly. tests/sim/plant_oracle.py is an independent numpy implementation of the same model
that tests/sim/test_plant_oracle.py holds these loops to.
"""
from __future__ import annotations

import math

import numpy as np

from mitotiani.compiled import compiled, wrap_angle  # the host's angle wrap, one for both

GRAY = (0, 1, 3, 2)


@compiled
def pose_between(path, j, f, out):
    """out (n, 3): the poses a fraction f of the way from sub-step j of path (K+1, n, 3) to
    j + 1, the heading turned the short way round."""
    for r in range(path.shape[1]):
        for c in range(2):
            out[r, c] = path[j, r, c] + f * (path[j + 1, r, c] - path[j, r, c])
        th = path[j, r, 2]
        out[r, 2] = wrap_angle(th + f * wrap_angle(path[j + 1, r, 2] - th))


@compiled
def motors(x, duty, emf, r_int, phi, gam, decay1, r_ohm, coulomb, k_over_r, load, k_steps, states):
    """Advance every wheel's [current, shaft speed, shaft angle] (x (nw, 3), in place) by
    k_steps exact zero-order-hold sub-steps at its duty (nw,) clipped to [-1, 1] times its
    robot's battery terminal voltage, with stick-slip Coulomb friction and an external
    shaft torque load (nw,); states (K+1, nw, 3) gets the path. Robot r's pack (EMF emf[r],
    internal resistance r_int[r]) feeds both its wheels: at each sub-step its terminal
    voltage is the quasi-static one for the wheels' speeds (motor.py). Every other
    argument is per wheel (each wheel has its own gearmotor as built): phi (nw, 3, 3),
    gam (nw, 2, 3), the rest (nw,)."""
    for r in range(x.shape[0] // 2):
        e, sag = emf[r], r_int[r]
        for w in range(2 * r, 2 * r + 2):
            states[0, w, 0], states[0, w, 1], states[0, w, 2] = x[w, 0], x[w, 1], x[w, 2]
        for j in range(k_steps):
            volts = e
            if sag > 0.0:          # V = E - R_int sum(d i), i = (d V - k w) / R, solved for V
                num, den = e, 1.0
                for w in range(2 * r, 2 * r + 2):
                    dw = min(max(duty[w], -1.0), 1.0)
                    num += sag * dw * k_over_r[w] * x[w, 1]
                    den += sag * dw * dw / r_ohm[w]
                volts = num / den
            for w in range(2 * r, 2 * r + 2):
                i, om, q = x[w, 0], x[w, 1], x[w, 2]
                v = min(max(duty[w], -1.0), 1.0) * volts
                ext = load[w]
                drive = v * k_over_r[w] + ext     # the stall torque the wheel feels at rest
                coulomb_w = coulomb[w]
                if om > 0.0:
                    d = 1.0
                elif om < 0.0:
                    d = -1.0
                elif abs(drive) > coulomb_w:
                    d = 1.0 if drive > 0.0 else -1.0
                else:
                    d = 0.0
                if d == 0.0:           # held by static friction: only the current moves
                    iss = v / r_ohm[w]
                    i = iss + (i - iss) * decay1[w]
                else:
                    ph, ga = phi[w], gam[w]
                    tf = -coulomb_w * d + ext
                    ni = i * ph[0, 0] + om * ph[1, 0] + q * ph[2, 0] + v * ga[0, 0] + tf * ga[1, 0]
                    no = i * ph[0, 1] + om * ph[1, 1] + q * ph[2, 1] + v * ga[0, 1] + tf * ga[1, 1]
                    nq = i * ph[0, 2] + om * ph[1, 2] + q * ph[2, 2] + v * ga[0, 2] + tf * ga[1, 2]
                    if no * d < 0.0:   # met zero speed: stops there
                        no = 0.0
                    i, om, q = ni, no, nq
                x[w, 0], x[w, 1], x[w, 2] = i, om, q
                states[j + 1, w, 0], states[j + 1, w, 1], states[j + 1, w, 2] = i, om, q


@compiled
def bodies(states, pose, travel_scale, noise, half_base_inv, k_steps, path):
    """Move every robot (pose (n, 3), in place) along exact arcs, one per sub-step, from its
    wheels' ground travel (shaft angle change x travel_scale (nw,) x noise) and its wheel
    base (half_base_inv (n,) = 0.5 / base); path (K+1, n, 3)."""
    for r in range(pose.shape[0]):
        px, py, th = pose[r, 0], pose[r, 1], pose[r, 2]
        path[0, r, 0], path[0, r, 1], path[0, r, 2] = px, py, th
        scale_l, scale_r, hb = travel_scale[2 * r], travel_scale[2 * r + 1], half_base_inv[r]
        for j in range(k_steps):
            dl = (states[j + 1, 2 * r, 2] - states[j, 2 * r, 2]) * scale_l * noise[j, 2 * r]
            dr = (states[j + 1, 2 * r + 1, 2] - states[j, 2 * r + 1, 2]) * scale_r * noise[j, 2 * r + 1]
            ds = 0.5 * (dl + dr)
            half = (dr - dl) * hb
            chord = ds if half == 0.0 else ds * math.sin(half) / half
            px += chord * math.cos(th + half)
            py += chord * math.sin(th + half)
            th += 2.0 * half
            path[j + 1, r, 0], path[j + 1, r, 1], path[j + 1, r, 2] = px, py, th
        pose[r, 0], pose[r, 1] = px, py
        pose[r, 2] = wrap_angle(th)


@compiled
def edges(angles, scale, t0_us, h_us, phase, wheels_per_robot, starts, out, robot_of):
    """One edge per count boundary (floor(angle x scale)) crossed between the samples of
    angles (K+1, nw), taken every h_us from t0_us, timed by linear interpolation, written
    as uint32 rows out[:m] = [t_us, wheel | ab << 8] (mt_sil_edge's layout) sorted by robot
    then time (ties: lower wheel first), robot_of[:m] each edge's robot, starts (n + 1,)
    where each robot's rows start and the last one's end. The A/B levels are those of
    count - phase[wheel]. Returns m; when out (or robot_of) has fewer rows than m, nothing
    is written: call again with room for m. (Buffers the caller keeps: numpy takes
    microseconds to box a new array or to tell its address.)"""
    k_steps, nw = angles.shape[0] - 1, angles.shape[1]
    total = 0
    for w in range(nw):
        for j in range(k_steps):
            total += abs(int(math.floor(angles[j + 1, w] * scale)) - int(math.floor(angles[j, w] * scale)))
    if total > out.shape[0] or total > robot_of.shape[0]:
        return total
    tmp_t = np.empty(total)
    tmp_v = np.empty(total, dtype=np.uint32)
    head = np.empty(wheels_per_robot, dtype=np.intp)
    end = np.empty(wheels_per_robot, dtype=np.intp)
    m = 0
    for r in range(nw // wheels_per_robot):
        start = starts[r] = m
        for side in range(wheels_per_robot):
            w = wheels_per_robot * r + side
            head[side] = m
            for j in range(k_steps):
                q0, q1 = angles[j, w], angles[j + 1, w]
                c0, c1 = int(math.floor(q0 * scale)), int(math.floor(q1 * scale))
                step = 1 if c1 > c0 else -1
                for c in range(c0, c1, step):
                    b = c + 1 if step > 0 else c          # boundary crossed
                    frac = (b / scale - q0) / (q1 - q0)
                    frac = min(max(frac, 0.0), 1.0)
                    tmp_t[m] = (j + frac) * h_us
                    new_count = (b if step > 0 else b - 1) - phase[w]
                    tmp_v[m] = side | (GRAY[new_count & 3] << 8)
                    m += 1
            end[side] = m
        # Merge the robot's wheels by time (each is already in time order).
        for k in range(start, m):
            best = -1
            for side in range(wheels_per_robot):
                if head[side] < end[side] and (best < 0 or tmp_t[head[side]] < tmp_t[head[best]]):
                    best = side
            src = head[best]
            head[best] += 1
            out[k, 0] = np.uint32((t0_us + int(tmp_t[src])) & 0xFFFFFFFF)
            out[k, 1] = tmp_v[src]
            robot_of[k] = r
    starts[nw // wheels_per_robot] = m
    return m


@compiled
def period(x, duty, phi, gam, wheel_c, robot_c, load, pose, noise, scale, t0_us, h_us, phase,
           path, states, starts, out, robot_of):
    """One plant period of noise.shape[0] sub-steps for all robots (two wheels each):
    motors, then bodies, then the encoder edges of the period, as `edges` writes and
    returns them (when out is too small, call `edges` again on states[:, :, 2] with room).
    The fixed arguments come packed, few arguments being a cheaper call: wheel_c (5, nw)
    rows decay1, r_ohm, coulomb, k_over_r, travel_scale; robot_c (3, n) rows emf, r_int,
    half_base_inv."""
    k_steps = noise.shape[0]
    motors(x, duty, robot_c[0], robot_c[1], phi, gam, wheel_c[0], wheel_c[1], wheel_c[2], wheel_c[3],
           load, k_steps, states)
    bodies(states, pose, wheel_c[4], noise, robot_c[2], k_steps, path)
    return edges(states[:, :, 2], scale, t0_us, h_us, phase, 2, starts, out, robot_of)
