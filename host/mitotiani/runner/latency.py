"""Poses measured at a frame's capture time, predicted forward to the control time (when
the host got the frame): the camera's latency otherwise shows up as a lag of
(speed x latency) in every measured position and, worse, in every heading, and the DDR
mapping's heading loop (gain v / l) oscillates once the total delay nears 0.1 s.

The prediction replays the commands this host sent over that interval through the
unicycle model (eq. 10), in the spirit of a Smith predictor: unlike a filter's velocity
it knows about a turn the moment it was commanded."""
from __future__ import annotations

from collections import deque

import numpy as np

from mitotiani.vision.track import wrap


class ForwardPredictor:
    """`command_delay_s`: from sending a command to the wheels following it (radio
    latency); `enabled = False` hands the capture-time poses through."""

    def __init__(self, n: int, enabled: bool = True, command_delay_s: float = 0.0,
                 history_s: float = 2.0):
        self.enabled, self.delay, self.history_s = enabled, float(command_delay_s), history_s
        zero = np.zeros(n)
        self._zero = (zero, zero, zero)
        # (t, v, omega, omega / 2): the half rate is the midpoint's, kept with the command
        self._sent: deque[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = deque()

    def commanded(self, t: float, v: np.ndarray, omega: np.ndarray) -> None:
        """Record the unicycle speeds (n,) sent at time t (after saturation)."""
        w = np.array(omega, float)
        self._sent.append((t + self.delay, np.array(v, float), w, 0.5 * w))
        # Keep one command older than the horizon: it is the one in effect at its start.
        while len(self._sent) > 1 and self._sent[1][0] < t - self.history_s:
            self._sent.popleft()

    def _in_effect(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # The latest command at or before t, searched from the newest: t is within a
        # latency of now, the history holds seconds of commands (in time order).
        for t_eff, v_k, w_k, half_w in reversed(self._sent):
            if t_eff <= t:
                return v_k, w_k, half_w
        return self._zero   # before the first command the robots stand still

    def __call__(self, stamp: float, pose: np.ndarray, seen: np.ndarray,
                 now: float) -> np.ndarray:
        """Poses (n, 3) at `now` from poses (n, 3) captured at `stamp`."""
        if not self.enabled or not now > stamp:
            return pose
        cuts = []                            # command times inside (stamp, now), in order
        for t, *_ in reversed(self._sent):
            if t <= stamp:
                break
            if t < now:
                cuts.append(t)
        cuts.reverse()
        out = pose.copy()
        x, y, th = out[:, 0], out[:, 1], pose[:, 2]     # x, y: views, moved in place
        for a, b in zip([stamp, *cuts], [*cuts, now]):
            v, w, half_w = self._in_effect(a)
            dt = b - a
            mid = th + half_w * dt           # midpoint heading: exact to second order
            step = v * dt
            x += step * np.cos(mid)
            y += step * np.sin(mid)
            th = th + w * dt
        out[:, 2] = wrap(th)
        return out
