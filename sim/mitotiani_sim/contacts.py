"""Contacts between robot bodies, and with the workspace walls (docs/simulator.md).

Bodies are discs of the description's body_radius_m about the axle centre. After the plant
has moved every robot over a control period (its sub-step path), the robots that may have
touched are found once (broad phase: a cKDTree on the period's start, within 2r plus the
farthest any robot travelled) and only they are replayed sub-step by sub-step: each
sub-step's kinematic displacement, then a few rounds of positional projection (position-
based dynamics): overlapping pairs are pushed apart along their normal, half each, and
their relative sliding is cut by up to μ × the depth pushed (Coulomb friction on
positions); a wall pushes a body back inside. Headings are left alone (no contact torque).

The wheels keep turning as the motors drive them while the body is held: a blocked robot's
wheels slip on the floor and its encoders count travel that did not happen. How far each
body was moved from where its wheels took it is what `resolve` returns: the plant turns
that slide of the tyres on the floor into their friction load on the motors
(Plant.hold, plant/traction.py), so a blocked robot's current rises and a pushed robot's
wheels are dragged.

A period with no robot near another or near a wall costs the broad phase only and changes
nothing, bit for bit.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from mitotiani.compiled import compiled

ITERATIONS = 4          # projection rounds per sub-step: enough for small clusters
_SIDES = ("x-", "x+", "y-", "y+")


class Contacts:
    """The contact model of one world; `resolve` after each plant period, `drain` the events."""

    def __init__(self, body_radius: float, walls: tuple[float, float] | None = None,
                 robots: bool = True, friction: float = 0.5):
        if not body_radius > 0:
            raise ValueError(f"body radius must be > 0, got {body_radius!r}")
        self.r, self.mu, self.robots = float(body_radius), float(friction), robots
        self.half = None if walls is None else 0.5 * np.asarray(walls, float) - self.r
        if self.half is not None and (self.half <= 0).any():
            raise ValueError(f"walls {walls} leave no room for a body of radius {body_radius}")
        self._touching: set[tuple] = set()       # pairs and (robot, side) in contact last period
        self._events: list[dict] = []
        self.count = 0                             # contact onsets so far

    def resolve(self, path: np.ndarray, pose: np.ndarray, t0_s: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Correct the path (K+1, n, 3) and end pose (n, 3) of the period that began at
        world time t0_s, in place. Returns the robots that were near anything (k,) and how
        far the correction moved each one's end position (k, 2) [m], or None when no robot
        was near anything (nothing changed)."""
        start = path[0, :, :2]
        reach = float(np.sqrt(np.max(np.sum((path[:, :, :2] - start) ** 2, axis=2))))
        near = np.zeros(len(start), bool)
        pairs = np.zeros((0, 2), int)
        if self.robots and len(start) > 1:
            pairs = cKDTree(start).query_pairs(2 * self.r + 2 * reach, output_type="ndarray")
            near[pairs.ravel()] = True
        if self.half is not None:
            near |= (np.abs(start) > self.half - reach).any(axis=1)
        if not near.any():
            self._touch(set(), t0_s)
            return None
        idx = np.flatnonzero(near)
        local = np.full(len(start), -1)
        local[idx] = np.arange(len(idx))
        pairs = local[pairs]
        moves = np.diff(path[:, idx, :2], axis=0)          # the wheels' travel per sub-step
        hit_pair = np.zeros(len(pairs), np.bool_)
        hit_wall = np.zeros((len(idx), 4), np.bool_)
        half = np.full(2, np.inf) if self.half is None else self.half
        kinematic = path[-1, idx, :2].copy()
        path[1:, idx, :2] = _replay(path[0, idx, :2].copy(), moves, pairs, half, self.r,
                                    self.mu, ITERATIONS, hit_pair, hit_wall)
        pose[idx, :2] = path[-1, idx, :2]
        touched = set(zip(idx[pairs[hit_pair, 0]].tolist(), idx[pairs[hit_pair, 1]].tolist()))
        rows, sides = np.nonzero(hit_wall)
        touched.update((int(idx[r]), _SIDES[w]) for r, w in zip(rows, sides))
        self._touch(touched, t0_s)
        return idx, pose[idx, :2] - kinematic

    def _touch(self, touched: set[tuple], t_s: float) -> None:
        """Log each contact as it begins (a pair or a robot and a wall)."""
        for key in sorted(touched - self._touching, key=str):
            a, b = key
            event = {"t": t_s, "kind": "contact", "robot": a}
            event.update({"wall": b} if isinstance(b, str) else {"other": b})
            self._events.append(event)
        self.count += len(touched - self._touching)
        self._touching = touched

    def drain(self) -> list[dict]:
        """The contact events since the last drain (world time t, robot indices)."""
        out, self._events = self._events, []
        return out


@compiled
def _replay(q, moves, pairs, half, r, mu, iterations, hit_pair, hit_wall):
    """Positions (K, k, 2) of k robots from q (k, 2) after each sub-step's move (K, k, 2),
    each followed by up to `iterations` Gauss-Seidel rounds of projection over the pairs
    (m, 2) and the walls (|x|, |y| <= half); marks the pairs and walls (side x-, x+, y-,
    y+) that pushed. A compiled loop: numpy's per-call cost, times sub-steps and rounds,
    made a crowd of 1,000 cost ~27x the plant step (now ~3x)."""
    out = np.empty_like(moves)
    before = np.empty_like(q)
    reach2 = 4.0 * r * r
    for s in range(moves.shape[0]):
        for a in range(q.shape[0]):
            before[a, 0], before[a, 1] = q[a, 0], q[a, 1]
            q[a, 0] += moves[s, a, 0]
            q[a, 1] += moves[s, a, 1]
        for _ in range(iterations):
            pushed = False
            for p in range(pairs.shape[0]):
                i, j = pairs[p, 0], pairs[p, 1]
                dx, dy = q[i, 0] - q[j, 0], q[i, 1] - q[j, 1]
                dist2 = dx * dx + dy * dy
                if dist2 >= reach2:
                    continue
                dist = math.sqrt(dist2)
                nx, ny = (dx / dist, dy / dist) if dist > 1e-12 else (1.0, 0.0)
                depth = 2.0 * r - dist
                # Friction: the pair's relative sliding this sub-step, cut by <= mu x depth.
                sx = (q[i, 0] - before[i, 0]) - (q[j, 0] - before[j, 0])
                sy = (q[i, 1] - before[i, 1]) - (q[j, 1] - before[j, 1])
                sn = sx * nx + sy * ny
                sx, sy = sx - sn * nx, sy - sn * ny
                mag = math.sqrt(sx * sx + sy * sy)
                f = 0.5 * min(mag, mu * depth) / max(mag, 1e-12)
                mx, my = 0.5 * depth * nx - f * sx, 0.5 * depth * ny - f * sy
                q[i, 0] += mx
                q[i, 1] += my
                q[j, 0] -= mx
                q[j, 1] -= my
                hit_pair[p] = True
                pushed = True
            for a in range(q.shape[0]):
                for ax in range(2):
                    if q[a, ax] > half[ax]:
                        q[a, ax] = half[ax]
                        hit_wall[a, 2 * ax + 1] = True
                        pushed = True
                    elif q[a, ax] < -half[ax]:
                        q[a, ax] = -half[ax]
                        hit_wall[a, 2 * ax] = True
                        pushed = True
            if not pushed:
                break
        out[s] = q
    return out
