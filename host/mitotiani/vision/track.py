"""Per-robot constant-velocity Kalman filters on (x, y, theta), vectorised over robots:
angle unwrapping, outlier gating, coasting for a few frames, then lost."""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from .frame_checks import check_timestamp

# Rate standard deviation of a (re)started track: nothing is known but that robots are
# slow (m/s, m/s, rad/s). A track has a velocity estimate once measurements have at least
# halved it.
RESTART_RATE_SIGMA = np.array([0.5, 0.5, 4.0])
KNOWN_RATE_FRACTION = 0.5


class TrackState(IntEnum):
    """What a robot's pose is worth, best first; MEASURED and COASTING are valid."""
    MEASURED = 0        # a detection was accepted this frame
    COASTING = 1        # predicted from its last measurement with a velocity estimate
    NO_VELOCITY = 2     # missed, and its track has no velocity yet (measured at one
                        # instant since it (re)started): where it went is unknown, so
                        # its pose is not valid (it is still searched for)
    LOST = 3            # missed more than max_coast_frames
    NEVER_SEEN = 4


@dataclass(frozen=True)
class TrackerSettings:
    # Acceleration standard deviation per frame (piecewise-constant white acceleration),
    # half the reference robot's maximum (Bar-Shalom et al. advise 0.5 to 1 times it; the
    # low end smooths most): wheels 120 rad/s^2 x 21.5 mm = 2.6 m/s^2, and
    # 2 x 2.6 / 0.095 m = 54 rad/s^2 for the heading.
    accel_sigma: float = 1.3          # m/s^2
    alpha_sigma: float = 27.0         # rad/s^2
    # Frame-to-frame measurement noise assumed for a real camera (rendered frames repeat
    # to ~0.05 mm): with the process noise above it sets how much the filter smooths.
    meas_sigma_m: float = 0.001
    meas_sigma_rad: float = 0.005
    gate_m: float = 0.08              # innovation radius beyond which a detection is refused
    gate_sigmas: float = 5.0          # ... or this many predicted standard deviations if more
    max_coast_frames: int = 5         # missed frames before a robot is lost

    def __post_init__(self) -> None:
        if self.max_coast_frames < 0 or self.gate_m <= 0:
            raise ValueError("TrackerSettings: max_coast_frames >= 0 and gate_m > 0 required")


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles to (-pi, pi]. np.mod of a tiny negative number rounds to 2 pi, which would
    give -pi: that edge is moved to pi."""
    out = np.pi - np.mod(np.pi - angle, 2 * np.pi)
    return np.where(out <= -np.pi, np.pi, out)


class Tracker:
    """State per robot and axis (x, y, unwrapped theta): value, rate and their 2x2
    covariance, kept as separate (n, 3) arrays so every step is a few numpy operations."""

    def __init__(self, n: int, settings: TrackerSettings = TrackerSettings()):
        self.settings = settings
        self.n = n
        self.value = np.full((n, 3), np.nan)
        self.rate = np.zeros((n, 3))
        self.p00 = np.zeros((n, 3))
        self.p01 = np.zeros((n, 3))
        self.p11 = np.zeros((n, 3))
        self.time = np.full(n, np.nan)
        self.missed = np.full(n, settings.max_coast_frames + 1)
        self.rate_known = np.zeros(n, bool)   # the last measurement left a velocity estimate
        self.last_t = -np.inf
        self.q = np.array([settings.accel_sigma, settings.accel_sigma, settings.alpha_sigma]) ** 2
        self.r = np.array([settings.meas_sigma_m, settings.meas_sigma_m, settings.meas_sigma_rad]) ** 2

    @property
    def tracked(self) -> np.ndarray:
        """Robots with a track (measured recently enough): searched for and gated."""
        return self.missed <= self.settings.max_coast_frames

    def state(self) -> np.ndarray:
        """(n,) TrackState values (uint8) after the last update."""
        out = np.where(self.rate_known, TrackState.COASTING, TrackState.NO_VELOCITY)
        out = np.where(self.missed == 0, TrackState.MEASURED, out)
        out = np.where(self.tracked, out, TrackState.LOST)
        return np.where(np.isnan(self.time), TrackState.NEVER_SEEN, out).astype(np.uint8)

    @property
    def valid(self) -> np.ndarray:
        """Robots whose pose can be used: measured now, or coasting on a velocity."""
        return self.state() <= TrackState.COASTING

    def elapsed(self, t: float) -> np.ndarray:
        return np.maximum(np.where(np.isnan(self.time), 0.0, t - self.time), 0.0)

    def predict(self, t: float) -> np.ndarray:
        """Poses (n, 3) predicted at time t (NaN for robots never seen); state unchanged."""
        dt = self.elapsed(t)[:, None]
        pose = self.value + self.rate * dt
        pose[:, 2] = wrap(pose[:, 2])
        return pose

    def position_sigma(self, t: float) -> np.ndarray:
        """Predicted position standard deviation (n,), for sizing search regions."""
        dt = self.elapsed(t)
        p00 = self.p00[:, :2] + 2 * dt[:, None] * self.p01[:, :2] + dt[:, None] ** 2 * self.p11[:, :2] \
            + self.q[:2] * dt[:, None] ** 4 / 4
        return np.sqrt(p00.sum(axis=1))

    def update(self, t: float, measured: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance to time t with measurements (n, 3), NaN rows where a robot was not
        seen. Returns (accepted, rejected) masks (n,). A non-finite t, or one before the
        previous update's, raises VisionError and changes nothing."""
        t = check_timestamp(t, self.last_t)
        s = self.settings
        z = np.asarray(measured, np.float64).reshape(self.n, 3)
        has = ~np.isnan(z).any(axis=1)
        fresh = ~self.tracked  # lost or never seen: any detection restarts the track
        dt = self.elapsed(t)[:, None]
        # Predict: F = [[1, dt], [0, 1]]; Q = G G^T sigma^2 with G = [dt^2 / 2, dt], a
        # constant acceleration of standard deviation sigma over the interval.
        v = self.value + self.rate * dt
        p00 = self.p00 + 2 * dt * self.p01 + dt ** 2 * self.p11 + self.q * dt ** 4 / 4
        p01 = self.p01 + dt * self.p11 + self.q * dt ** 3 / 2
        p11 = self.p11 + self.q * dt ** 2
        # Innovation, heading unwrapped around the prediction.
        innov = z - v
        innov[:, 2] = wrap(innov[:, 2])
        S = p00 + self.r
        dist = np.hypot(innov[:, 0], innov[:, 1])
        gate = np.maximum(s.gate_m, s.gate_sigmas * np.sqrt(S[:, 0] + S[:, 1]))
        ok_gate = np.nan_to_num(dist) <= gate
        accept = has & (fresh | ok_gate)
        rejected = has & ~accept
        restart = accept & fresh
        upd = accept & ~fresh
        k0, k1 = p00 / S, p01 / S
        every = bool(upd.all())   # the usual frame: every robot updated, no masks needed
        iu = innov if every else np.where(upd[:, None], innov, 0.0)
        v = v + k0 * iu
        rate = self.rate + k1 * iu
        if every:
            p00, p01, p11 = (1 - k0) * p00, (1 - k0) * p01, p11 - k1 * p01
        else:
            m = upd[:, None]
            p00, p01, p11 = (np.where(m, (1 - k0) * p00, p00), np.where(m, (1 - k0) * p01, p01),
                             np.where(m, p11 - k1 * p01, p11))
        if restart.any():
            # Restarted tracks: at the measurement, unknown velocity.
            r = restart[:, None]
            v = np.where(r, z, v)
            rate = np.where(r, 0.0, rate)
            p00 = np.where(r, self.r, p00)
            p01 = np.where(r, 0.0, p01)
            p11 = np.where(r, RESTART_RATE_SIGMA ** 2, p11)
        live = ~np.isnan(self.time) | restart
        self.value = np.where(live[:, None], v, self.value)
        self.rate, self.p00, self.p01, self.p11 = rate, p00, p01, p11
        self.time = np.where(live, t, self.time)
        self.missed = np.where(accept, 0, np.minimum(self.missed + 1, s.max_coast_frames + 1))
        # p11 is the posterior where a measurement was accepted: judged there, kept while
        # coasting (the predicted p11 grows with every missed frame).
        known = (p11 <= (KNOWN_RATE_FRACTION * RESTART_RATE_SIGMA) ** 2).all(axis=1)
        self.rate_known = np.where(accept, known, self.rate_known & self.tracked)
        self.last_t = t
        # A lost robot's last velocity means nothing any more: keep its last position.
        self.rate[~self.tracked] = 0.0
        return accept, rejected

    def poses(self) -> np.ndarray:
        """Current estimates (n, 3), heading wrapped."""
        out = self.value.copy()
        out[:, 2] = wrap(out[:, 2])
        return out
