"""Safety filter: the formation command u changed as little as possible so that no two
robots collide and none leaves the workspace (docs/safety.md).

Control barrier functions on the control points P (a single integrator, Ṗ = u, exactly,
through eq. 11). Each body is a disc of radius r about the axle centre and P lies ℓ ahead
of it, so the disc of radius ρ = r + |ℓ| about P contains the body whatever the heading:

    pair   h_ij = ‖P_i − P_j‖² − D_ij²,  D_ij = ρ_i + ρ_j + margin
           ḣ_ij ≥ −γ h_ij   ⇔   −2 (P_i − P_j)ᵀ (u_i − u_j) ≤ γ h_ij
    walls  h = X_i ∓ x_i (and y),        X_i = W/2 − ρ_i − margin
           ±u_ix ≤ γ (X_i ∓ x_i)

The wheel limits are linear in u too (eq. 11–12 in the body frame: |v ± (L/2ℓ) ℓω| ≤ R ω_max),
so the exact limit is a diamond, not a box: two two-sided rows per robot.

One QP, min ‖u − u_nom‖², for all robots at once (OSQP, sparse): the pair rows couple the
robots, so per-robot closed forms would either be conservative (each robot takes half) or
not respect the wheel limits jointly. But only where it is needed: a command whose executed
velocity (after the mapping's wheel saturation) already satisfies every barrier is returned
unchanged, bit for bit, and the QP covers only the connected groups of neighbours (pairs
within the sensing radius, from a cKDTree) that contain a violated barrier.

The loop's lag (docs/safety.md, "The lag"): a command acts only after the radio's latency
and the firmware slews each wheel's setpoint at its acceleration limit. The filter keeps a
model of every wheel (its setpoint slewed by a·T per frame towards what was sent), asks of
the new command only wheel speeds the slew reaches within the frame (so the robot does
what the barrier assumed), and puts the barriers on the points predicted over the latency
with the modelled wheels, P̂ = P + latency · Ṗ(wheels): where the new command starts from.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from mitotiani.control import safety_kernel as kernel
from mitotiani.control.safety_qp import solve_qp

# The QP's solution is accurate to the solver's tolerance: aim slightly inside the wheel
# diamond so that the mapping's saturation does not scale the safe command back out of it.
_WHEEL_SHRINK = 1.0 - 1e-6
_ROUNDS = 8               # of adding violated pair rows; one or two are the rule
_ROW_TOL = 1e-9


class PairRows(NamedTuple):
    """A frame's pair rows −2dᵀ(u_i − u_j) ≤ b (SafetyFilter.rows())."""
    d: np.ndarray              # (m, 2) P_i − P_j
    h: np.ndarray              # (m,) the barrier ‖d‖² − D²
    b: np.ndarray              # (m,) the rows' bounds: γh less the allowance
    bad: np.ndarray            # (m,) bool: violated at the executed nominal command
    supp: np.ndarray           # (m,) the largest the row gets over the reachable commands


class Allowance(NamedTuple):
    """A frame's allowance() for what the wheel model leaves out, per robot."""
    turn: np.ndarray           # (n,) t: P's velocity off by up to this with the wheels held
    lag: np.ndarray            # (n, 2) Δr: the wheels' last modelled step (r₊, r₋)
    bound: np.ndarray          # (n,) e: no pair row gives up more than 2‖d‖(e_i + e_j)


@dataclass(frozen=True)
class FilterResult:
    u: np.ndarray              # (n, 2) the command to map to the wheels
    changed: np.ndarray        # (n,) bool: the filter changed this robot's command
    solved: bool = True        # False: a group's QP failed, its robots were stopped

    def detail(self, u_nom: np.ndarray, names: list[str]) -> dict:
        """What a "safety_filter" log event says about this frame."""
        du = np.hypot(*(self.u - u_nom).T)
        return {"robots": [names[i] for i in np.flatnonzero(self.changed)],
                "max_du": round(float(du.max()), 6), "solved": self.solved}


class SafetyFilter:
    """Pair and boundary barriers plus wheel limits on the control points of n robots."""

    def __init__(self, body_radius: np.ndarray, ell: np.ndarray, wheel_radius: np.ndarray,
                 wheel_base: np.ndarray, max_wheel_speed: np.ndarray, *,
                 workspace: tuple[float, float] | None, margin: float, gamma: float,
                 sensing_radius: float = 0.0, lead_s: float = 0.0,
                 slew_per_frame: np.ndarray | float = np.inf, period_s: float = 0.0):
        as_n = lambda a: np.broadcast_to(np.asarray(a, float), np.shape(ell)).copy()  # noqa: E731
        self.ell = np.asarray(ell, float)
        self.rho = as_n(body_radius) + np.abs(self.ell)    # disc about P holding the body
        self.speed = as_n(wheel_radius) * as_n(max_wheel_speed)     # R ω_max
        self.kappa = as_n(wheel_base) / (2.0 * self.ell)             # L / 2ℓ
        self.margin, self.gamma = float(margin), float(gamma)
        self.half = None if workspace is None else \
            0.5 * np.asarray(workspace, float)[None, :] - (self.rho + self.margin)[:, None]
        # The fastest a point can move inside the wheel diamond: at one of its vertices.
        self.u_max = float(np.max(self.speed * np.maximum(1.0, 1.0 / np.abs(self.kappa))))
        self._fixed = np.zeros(len(self.ell), bool)     # of the frame being filtered
        self.lead_s = float(lead_s)
        # R × (wheel acceleration limit) × frame period: how far a rim speed moves in a frame
        # (inf: the wheels take any command at once). The model of the rim speeds
        # (v + κℓω, v − κℓω), from rest, as the firmware's slew takes them.
        self.slew = as_n(slew_per_frame)
        self.set_wheels(np.zeros((len(self.ell), 2)))
        self.period_s = float(period_s)     # the frame the wheels are held for; 0: ignore
        d = 2.0 * self.rho.max() + self.margin
        # The largest allowance e (allowance()) per robot: ‖Ṗ‖|ω| peaks on the spot.
        omega_max = np.max(self.speed / np.abs(self.kappa * self.ell))
        u = self.u_max * (1.0 + omega_max * 1.5 * self.period_s)     # + the turn in a frame
        if self.period_s and np.isfinite(self.slew).all():        # + the slew in a frame
            u += float(np.max(2.0 * self.slew * np.hypot(1.0, 1.0 / self.kappa)))
        self._last_rim = np.zeros((len(self.ell), 2))   # the modelled rims a frame ago
        # Beyond this, −2dᵀ(u_i − u_j) + 2‖d‖(e_i + e_j) ≤ 4‖d‖u ≤ γh holds for any
        # commands within the limits: such a pair can never constrain, so leaving it out
        # changes nothing.
        exact = (2.0 * u + np.hypot(2.0 * u, self.gamma * d)) / self.gamma
        self.sensing_radius = float(sensing_radius) or float(exact)

    @classmethod
    def from_config(cls, cfg) -> SafetyFilter:
        """For an ExperimentConfig whose [safety] table is enabled."""
        from mitotiani.control.ddr import DdrGeometry
        geoms = [DdrGeometry.from_robot(r.description) for r in cfg.robots]
        s = cfg.safety
        return cls(np.array([r.description.geometry.body_radius_m for r in cfg.robots]),
                   np.array([g.control_point_m for g in geoms]),
                   np.array([g.wheel_radius_m for g in geoms]),
                   np.array([g.wheel_base_m for g in geoms]),
                   np.array([g.max_wheel_speed_rad_s for g in geoms]),
                   workspace=cfg.workspace_m if s.boundary else None, margin=s.margin_m,
                   gamma=s.gamma_per_s, sensing_radius=s.sensing_radius_m,
                   **({"lead_s": s.command_latency_s + 1.0 / cfg.camera.fps,
                       "slew_per_frame": np.array([g.wheel_radius_m for g in geoms])
                       * np.array([r.description.limits.max_wheel_accel_rad_s2
                                   for r in cfg.robots]) / cfg.camera.fps,
                       "period_s": 1.0 / cfg.camera.fps}
                      if s.lag else {}))

    def start_clearance(self) -> tuple[float, float]:
        """(distance between axle centres, inset of the axle centres from the walls) at which
        every barrier holds whatever the headings: h_ij ≥ 0 needs ‖P_i − P_j‖ ≥ D_ij, and
        ‖P_i − P_j‖ ≥ ‖c_i − c_j‖ − 2|ℓ|_max. The inset is 0 without walls."""
        ell = float(np.abs(self.ell).max())
        spacing = 2.0 * float(self.rho.max()) + self.margin + 2.0 * ell
        inset = 0.0 if self.half is None else float(self.rho.max()) + self.margin + ell
        return spacing, inset

    # ------------------------------------------------------------------ the barriers
    def pairs(self, point: np.ndarray, active: np.ndarray | None = None,
              radius: float = 0.0) -> np.ndarray:
        """(m, 2) index pairs i < j of active robots within `radius` (0: the sensing
        radius), sorted by i."""
        idx = np.arange(len(point)) if active is None else np.flatnonzero(active)
        if len(idx) < 2:
            return np.zeros((0, 2), int)
        found = cKDTree(point[idx]).query_pairs(radius or self.sensing_radius,
                                                output_type="ndarray")
        found = idx[found]
        return found[np.argsort(found[:, 0], kind="stable")]

    def pair_terms(self, point: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """d = P_i − P_j (m, 2) and h_ij (m,): the barrier as defined (rows() computes the
        same in its compiled pass, with the rows)."""
        i, j = pairs[:, 0], pairs[:, 1]
        d = point[i] - point[j]
        dist = self.rho[i] + self.rho[j] + self.margin
        return d, np.einsum("ij,ij->i", d, d) - dist * dist

    def rows(self, pose: np.ndarray, point: np.ndarray, pairs: np.ndarray,
             allow: Allowance | None = None, u_exec: np.ndarray | None = None,
             jac: np.ndarray | None = None) -> PairRows:
        """The pair rows −2dᵀ(u_i − u_j) ≤ b of `pairs` (m, 2) at the points, in one
        compiled pass (control/safety_kernel.py). b = γh less what the row gives up for
        what the wheel model leaves out: for the turn with the wheels held, 2‖d‖(t_i + t_j);
        for the wheels' lag, the most the row rises while each wheel is anywhere between
        its last two modelled rim speeds (a box: the row is linear in the rims, so at its
        corners, term by term). `allow`: the frame's allowance(), computed here unless
        given. With u_exec (n, 2), whether each row is violated there; and each row's
        support: its largest value over the commands whose rims the slew reaches this
        frame (u is linear in the two rims, each in an interval, so the maximum is at the
        interval ends, term by term). jac: the frame's rim_jacobian(pose), if the caller
        has it."""
        allow = self.allowance(pose) if allow is None else allow
        jac = self.rim_jacobian(pose) if jac is None else jac
        m = len(pairs)
        out = PairRows(np.empty((m, 2)), np.empty(m), np.empty(m), np.empty(m, np.bool_),
                       np.empty(m))
        u = np.zeros_like(point) if u_exec is None else u_exec
        lo, hi = self._reach
        kernel.pair_rows(point, jac, np.ascontiguousarray(pairs),
                         self.rho, self.margin, self.gamma, allow.turn, allow.lag, u, lo, hi,
                         *out)
        return out

    def allowance(self, pose: np.ndarray, velocity: np.ndarray | None = None) -> Allowance:
        """What the wheel model leaves out, per robot. The turn t: the wheels are held for
        a frame while the heading turns by ωT, so P's velocity averages up to ‖Ṗ‖·|ω|·T/2
        away from the command. The lag Δr: each wheel follows its slewed setpoint up to a
        frame late (its PID), so its rim speed is anywhere between the last two modelled
        ones, a step Δr apart. Each row is then asked to hold for any of those
        (rows()). Zero without a wheel model. velocity: the modelled wheels' Ṗ, if the
        caller has it."""
        if not self.period_s:
            zero = np.zeros(len(pose))
            return Allowance(zero, np.zeros((len(pose), 2)), zero)
        rim = self.rim
        omega = (rim[:, 0] - rim[:, 1]) / (2.0 * self.kappa * self.ell)      # (r₊ − r₋) / L
        if velocity is None:
            velocity = self.point_velocity(pose, rim)
        turn = np.hypot(*velocity.T) * np.abs(omega) * (0.5 * self.period_s)
        lag = rim - self._last_rim
        # Either wheel moves P by √(1/4 + (1/2κ)²) per unit rim speed, whatever the heading.
        return Allowance(turn, lag, turn + np.abs(lag).sum(1) * np.hypot(0.5, 0.5 / self.kappa))

    def frame_radius(self, pose: np.ndarray, e: np.ndarray, active: np.ndarray) -> float:
        """The sensing radius of this frame: with the slew modelled every command a robot
        can get this frame (the QP's, its fallback's, braking, or a passed-through one
        once slewed) has its rims in the box reach() gives, so ‖u_i‖ is at most the
        largest at the box's four corners, s_i. A pair's row is then at most
        2‖d‖(s_i + s_j) and its allowance 2‖d‖(e_i + e_j): with U = max(s + e), the pair
        cannot bind where 4‖d‖U ≤ γ(‖d‖² − D²), as in __init__ with U for u. Never more
        than sensing_radius; that alone without the slew model."""
        if not (np.isfinite(self.slew).all() and active.any()):
            return self.sensing_radius
        lo, hi = self._reach
        # ‖Ṗ‖ does not depend on the heading: in the body frame Ṗ = (v, lat) with
        # v = (r₊ + r₋)/2, lat = (r₊ − r₋)/2κ (point_velocity).
        plus = np.stack([lo[:, 0], lo[:, 0], hi[:, 0], hi[:, 0]])
        minus = np.stack([lo[:, 1], hi[:, 1], lo[:, 1], hi[:, 1]])
        speed = np.hypot(0.5 * (plus + minus), 0.5 * (plus - minus) / self.kappa).max(axis=0)
        top = (speed + e)[active].max()
        d = 2.0 * self.rho.max() + self.margin
        return min(self.sensing_radius, (2.0 * top + np.hypot(2.0 * top, self.gamma * d))
                   / self.gamma)

    def wall_bounds(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds (n, 2) on u from the walls (±inf without a workspace)."""
        if self.half is None:
            inf = np.full(point.shape, np.inf)
            return -inf, inf
        return -self.gamma * (self.half + point), self.gamma * (self.half - point)

    # Per robot, compiled (control/safety_kernel.py, where each is written out); pose and
    # the (k, 2) arrays are those of `robots`.
    def saturated(self, pose: np.ndarray, u: np.ndarray, robots=slice(None)) -> np.ndarray:
        """u as the DDR mapping's wheel saturation leaves it: scaled by k ≤ 1 per robot
        (mitotiani.control.ddr.saturate_wheels)."""
        out = np.empty((len(u), 2))
        kernel.saturated(pose[:, 2], self.kappa[robots], self.speed[robots], u, out)
        return out

    def rims(self, pose: np.ndarray, u: np.ndarray, robots=slice(None)) -> np.ndarray:
        """(k, 2) rim speeds R ω of the two wheels, v ± κ·ℓω, that give P the velocity u."""
        out = np.empty((len(u), 2))
        kernel.rims(pose[:, 2], self.kappa[robots], u, out)
        return out

    def point_velocity(self, pose: np.ndarray, rim: np.ndarray, robots=slice(None)) -> np.ndarray:
        """Ṗ (k, 2) for rim speeds (k, 2): rims() inverted."""
        out = np.empty((len(rim), 2))
        kernel.point_velocity(pose[:, 2], self.kappa[robots], rim, out)
        return out

    def rim_jacobian(self, pose: np.ndarray, robots=slice(None)) -> np.ndarray:
        """(k, 2, 2) per robot: Ṗ = J (r₊, r₋), columns ∂Ṗ/∂r₊ and ∂Ṗ/∂r₋ (point_velocity
        as a matrix)."""
        out = np.empty((len(pose), 2, 2))
        kernel.rim_jacobian(pose[:, 2], self.kappa[robots], out)
        return out

    def executed(self, pose: np.ndarray, u: np.ndarray, robots=slice(None)) -> np.ndarray:
        """The point velocity u really gets by the frame's end: saturated by the mapping,
        then each wheel slewed at most a·T from the model (exactly u within both)."""
        if not np.isfinite(self.slew).any():
            return self.saturated(pose, u, robots)
        lo, hi = self.reach(robots)
        out = np.empty((len(u), 2))
        kernel.executed(pose[:, 2], self.kappa[robots], self.speed[robots], lo, hi, u, out)
        return out

    def braking(self, pose: np.ndarray, robots=slice(None)) -> np.ndarray:
        """Ṗ (k, 2) of robots told to stop: their wheels slewed towards 0."""
        lo, hi = self.reach(robots)
        return self.point_velocity(pose, np.clip(0.0, lo, hi), robots)

    def reach(self, robots=slice(None)) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest rim speeds (k, 2) the wheels can be at by the frame's end."""
        return self._reach[0][robots], self._reach[1][robots]

    def set_wheels(self, rim: np.ndarray) -> None:
        """Set the wheel model, and what the slew reaches from it in the next frame."""
        self.rim = rim
        step, top = self.slew[:, None], self.speed[:, None]
        self._reach = np.maximum(rim - step, -top), np.minimum(rim + step, top)

    # ------------------------------------------------------------------ the filter
    def __call__(self, pose: np.ndarray, point: np.ndarray, u_nom: np.ndarray,
                 active: np.ndarray | None = None,
                 fixed: np.ndarray | None = None) -> FilterResult:
        """pose (n, 3) axle centres, point (n, 2) control points, u_nom (n, 2); active (n,)
        robots to consider (unseen ones are neither filtered nor avoided); fixed (n,) active
        robots that will stand still whatever they are told: avoided, their u pinned at 0."""
        n = len(u_nom)
        act = np.ones(n, bool) if active is None else np.asarray(active, bool)
        self._fixed = np.zeros(n, bool) if fixed is None else np.asarray(fixed, bool) & act
        still = self._fixed | ~act
        # Ṗ of the modelled wheels: for the prediction and the allowance (else neither)
        velocity = self.point_velocity(pose, self.rim) if self.lead_s or self.period_s else None
        if self.lead_s:     # where the wheels take the points before u is reached
            point = point + self.lead_s * velocity
        allow = self.allowance(pose, velocity)
        jac = self.rim_jacobian(pose)
        self._last_rim = self.rim
        # Only the pairs within this frame's radius can bind at all, whatever the robots
        # are told (frame_radius): the barrier rows are theirs alone.
        radius = self.frame_radius(pose, allow.bound, act)
        pairs = self.pairs(point, act, radius)
        lo, hi = self.wall_bounds(point)
        u_exec = self.executed(pose, u_nom)
        u_exec[still] = self.braking(pose[still], still)
        rows = self.rows(pose, point, pairs, allow, u_exec, jac)
        d, b, pair_bad = rows.d, rows.b, rows.bad
        wall_bad = act & ((u_exec < lo) | (u_exec > hi)).any(axis=1)
        if not pair_bad.any() and not wall_bad.any():
            self._sent(pose, u_nom, still)
            return FilterResult(u_nom, np.zeros(n, bool))
        # The groups of robots linked by pairs within the sensing radius that hold a violated
        # barrier. Those groups are unions of the groups the rows' pairs link: when each of
        # these holds a violated barrier already, so does each of those (the rule in a
        # crowd), and the sensing radius's pairs are not needed.
        label, bad = _groups(pairs, n, pair_bad, wall_bad)
        if radius < self.sensing_radius and not bad[label[act]].all():
            label, bad = _groups(self.pairs(point, act), n, None, wall_bad)
            bad[label[pairs[pair_bad, 0]]] = True
        robots = np.flatnonzero(bad[label] & act)
        keep = bad[label[pairs[:, 0]]]
        pairs, d, b, supp = pairs[keep], d[keep], b[keep], rows.supp[keep]
        # Most candidate pairs never bind. With the wheel slew modelled, each robot's answer
        # lies in the box of rim speeds the slew reaches, so a row whose largest value over
        # those boxes is within its bound never binds: the rest are exactly the rows that
        # can. Without it, start from the rows that bind or nearly do. Either way, add any
        # row the answer violates and solve again: rows that hold at the optimum do not
        # move it, so it is the answer with every row.
        if np.isfinite(self.slew).all():
            use = supp > b
        else:
            rel = u_exec[pairs[:, 0]] - u_exec[pairs[:, 1]]
            use = -2.0 * np.einsum("ij,ij->i", d, rel) > np.minimum(0.5 * b, b)
        for _ in range(_ROUNDS):
            # (a group that failed brakes while the others keep their answers: the rows
            # between them are checked as any others)
            u, ok = self.solve(pose, u_nom, robots, pairs[use], d[use], b[use], lo, hi,
                               u_exec[robots], jac[robots])
            row = -2.0 * np.einsum("ij,ij->i", d, u[pairs[:, 0]] - u[pairs[:, 1]])
            missed = ~use & (row > b + _ROW_TOL)
            if not missed.any():
                break
            use |= missed
        changed = np.zeros(n, bool)
        changed[robots] = (u[robots] != u_nom[robots]).any(axis=1)
        changed &= ~self._fixed
        self._sent(pose, u, still)
        return FilterResult(u, changed, ok)

    def _sent(self, pose: np.ndarray, u: np.ndarray, still: np.ndarray) -> None:
        """The wheels of the frame's command (zero for robots that stop), through the slew."""
        if not (np.isfinite(self.slew).any() or self.lead_s):
            return
        target = self.rims(pose, self.saturated(pose, u))
        target[still] = 0.0
        self.set_wheels(np.clip(target, *self.reach()))

    def solve(self, pose, u_nom, robots, pairs, d, b, lo, hi, x0: np.ndarray | None = None,
              jac: np.ndarray | None = None) -> tuple[np.ndarray, bool]:
        """The QP over `robots` (pairs among them only): min ‖u − u_nom‖² subject to the
        pair rows, the wall bounds and the wheel diamond, group by group; the robots of a
        group that admits no command stop (False: some did).
        x0: the robots' executed nominal command (the warm start), and jac their rim
        Jacobians, if the caller has them."""
        k = len(robots)
        local = np.full(len(u_nom), -1)
        local[robots] = np.arange(0, 2 * k, 2)
        m = len(pairs)
        # Rows: m pair rows, the wall rows of the coordinates a wall can bound (those that
        # a wall leaves more than u_max of room cannot bind), then 2k wheel rows, written
        # straight into OSQP's CSC form (safety_kernel.qp_matrix).
        lo, hi = lo[robots].ravel(), hi[robots].ravel()
        wall = np.flatnonzero((lo > -self.u_max) | (hi < self.u_max))
        w = len(wall)
        th = pose[robots, 2]
        nnz = 4 * m + w + 4 * k
        ptr, idx, val = np.empty(2 * k + 1, np.int32), np.empty(nnz, np.int32), np.empty(nnz)
        kernel.qp_matrix(local[pairs[:, 0]], local[pairs[:, 1]], np.ascontiguousarray(d),
                         wall, np.cos(th), np.sin(th), self.kappa[robots], ptr, idx, val)
        A = sp.csc_matrix((val, idx, ptr), shape=(m + w + 2 * k, 2 * k))
        # The wheels: within their limit (a hair inside) and what the slew reaches this frame;
        # a robot that stands still has no room at all: its rows pin it to its braking.
        w_lo, w_hi = self.reach(robots)
        top = self.speed[robots, None] * _WHEEL_SHRINK
        w_lo, w_hi = np.maximum(w_lo, -top), np.minimum(w_hi, top)
        fix = self._fixed[robots]
        w_lo[fix] = w_hi[fix] = np.clip(0.0, w_lo[fix], w_hi[fix])
        lower = np.concatenate([np.full(m, -np.inf), lo[wall], w_lo.ravel()])
        upper = np.concatenate([b, hi[wall], w_hi.ravel()])
        if x0 is None:
            x0 = self.executed(pose[robots], u_nom[robots], robots)
            x0[fix] = self.braking(pose[robots][fix], robots[fix])
        x0 = x0.ravel()
        # Bodies already too close (h < 0), or a point outside its walls, may ask for more
        # than the wheels give: then ask only that no barrier gets worse (u = 0 would meet
        # those rows; the wheel rows stay, what the slew reaches).
        barrier = np.arange(len(lower)) < m + w
        relaxed = (np.where(barrier, np.minimum(lower, 0.0), lower),
                   np.where(barrier, np.maximum(upper, 0.0), upper))
        # Each group of robots the rows link is its own problem: the strict rows where it
        # admits a command, else "nothing worse", else its robots brake as hard as their
        # wheels allow; the other groups keep their answers (safety_qp.solve_qp).
        stages = [(lower, upper), relaxed]
        x, stage = solve_qp(u_nom[robots].ravel(), A, stages, x0,
                            self.rim_jacobian(pose[robots], robots) if jac is None else jac)
        out = u_nom.copy()
        out[robots] = x.reshape(k, 2)
        failed = stage == len(stages)       # no stage admits a command
        if failed.any():
            out[robots[failed]] = self.braking(pose[robots[failed]], robots[failed])
        return out, not failed.any()


def _groups(pairs: np.ndarray, n: int, pair_bad: np.ndarray | None,
            wall_bad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The connected components of the n robots linked by pairs: each robot's label, and
    per label whether it holds a violated pair row or wall."""
    label = np.empty(n, np.int64)
    bad = np.zeros(kernel.components(n, pairs[:, 0], pairs[:, 1], label), bool)
    if pair_bad is not None:
        bad[label[pairs[pair_bad, 0]]] = True
    bad[label[wall_bad]] = True
    return label, bad
