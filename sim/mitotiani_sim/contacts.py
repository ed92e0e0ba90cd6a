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
wheels slip on the floor and its encoders count travel that did not happen. The motors are
not loaded by the contact (their current does not rise): that needs the contact force in
the motor model, which this model does not compute.

A period with no robot near another or near a wall costs the broad phase only and changes
nothing, bit for bit.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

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

    def resolve(self, path: np.ndarray, pose: np.ndarray, t0_s: float) -> None:
        """Correct the path (K+1, n, 3) and end pose (n, 3) of the period that began at
        world time t0_s, in place."""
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
            return
        idx = np.flatnonzero(near)
        local = np.full(len(start), -1)
        local[idx] = np.arange(len(idx))
        pairs = local[pairs]
        moves = np.diff(path[:, idx, :2], axis=0)          # the wheels' travel per sub-step
        q = path[0, idx, :2].copy()
        touched: set[tuple] = set()
        for j in range(len(moves)):
            before = q.copy()
            q += moves[j]
            for _ in range(ITERATIONS):
                if not (self._pairs(q, before, pairs, idx, touched) |
                        self._walls(q, idx, touched)):
                    break
            path[j + 1, idx, :2] = q
        pose[idx, :2] = q
        self._touch(touched, t0_s)

    def _pairs(self, q, before, pairs, idx, touched) -> bool:
        if not len(pairs):
            return False
        i, j = pairs[:, 0], pairs[:, 1]
        d = q[i] - q[j]
        dist = np.hypot(d[:, 0], d[:, 1])
        hit = dist < 2 * self.r
        if not hit.any():
            return False
        i, j, d, dist = i[hit], j[hit], d[hit], dist[hit]
        normal = d / np.maximum(dist, 1e-12)[:, None]
        normal[dist < 1e-12] = (1.0, 0.0)                  # coincident: any direction
        depth = 2 * self.r - dist
        push = 0.5 * depth[:, None] * normal
        # Friction: the pair's relative sliding this sub-step, cut by at most μ × depth.
        slide = (q[i] - before[i]) - (q[j] - before[j])
        slide -= np.einsum("ij,ij->i", slide, normal)[:, None] * normal
        mag = np.hypot(slide[:, 0], slide[:, 1])
        cut = 0.5 * slide * (np.minimum(mag, self.mu * depth) / np.maximum(mag, 1e-12))[:, None]
        delta = np.zeros_like(q)
        np.add.at(delta, i, push - cut)
        np.add.at(delta, j, -push + cut)
        q += delta
        touched.update(zip(idx[i].tolist(), idx[j].tolist()))
        return True

    def _walls(self, q, idx, touched) -> bool:
        if self.half is None:
            return False
        out = np.abs(q) > self.half
        if not out.any():
            return False
        rows, axes = np.nonzero(out)
        for r, a in zip(rows.tolist(), axes.tolist()):
            touched.add((int(idx[r]), _SIDES[2 * a + (q[r, a] > 0)]))
        np.clip(q, -self.half, self.half, out=q)
        return True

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
