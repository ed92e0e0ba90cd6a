"""Poses measured at a frame's capture time, predicted forward to the control time (when
the host got the frame): the camera's latency otherwise shows up as a lag of
(speed x latency) in every measured position and, worse, in every heading, and the DDR
mapping's heading loop (gain v / l) oscillates once the total delay nears 0.1 s.

The prediction replays the commands this host sent over that interval through the
unicycle model (eq. 10), in the spirit of a Smith predictor: unlike a filter's velocity
it knows about a turn the moment it was commanded."""
from __future__ import annotations

import numpy as np


class ForwardPredictor:
    """`command_delay_s`: from sending a command to the wheels following it (radio
    latency); `enabled = False` hands the capture-time poses through."""

    def __init__(self, n: int, enabled: bool = True, command_delay_s: float = 0.0,
                 history_s: float = 2.0):
        self.enabled, self.delay, self.history_s = enabled, float(command_delay_s), history_s
        self.n = n
        if enabled:
            from mitotiani.runner import latency_kernel  # numba: compiled (or cached) on first use
            self._predict = latency_kernel.predict
        # The commands sent, oldest first: rows [start, stop) of (time in effect, v, omega),
        # in arrays the compiled loop reads as they are.
        self._times, self._v, self._w = np.empty(64), np.empty((64, n)), np.empty((64, n))
        self._start = self._stop = 0

    def commanded(self, t: float, v, omega) -> None:
        """Record the unicycle speeds (n arrays or lists) sent at time t (after saturation)."""
        if self._stop == len(self._times):
            self._make_room()
        k = self._stop
        self._times[k] = t + self.delay
        self._v[k], self._w[k] = v, omega
        self._stop = k + 1
        # Keep one command older than the horizon: it is the one in effect at its start.
        horizon, times = t - self.history_s, self._times
        while self._stop - self._start > 1 and times[self._start + 1] < horizon:
            self._start += 1

    def _make_room(self) -> None:
        """Move the kept commands to the front, or double the arrays when they fill more
        than half of them (moving them would be due again within a few frames)."""
        start, stop = self._start, self._stop
        if 2 * (stop - start) > len(self._times):     # np.resize keeps rows where they are
            size = 2 * len(self._times)
            self._times = np.resize(self._times, size)
            self._v = np.resize(self._v, (size, self.n))
            self._w = np.resize(self._w, (size, self.n))
            return
        count = stop - start
        for a in (self._times, self._v, self._w):
            a[:count] = a[start:stop]
        self._start, self._stop = 0, count

    def __call__(self, stamp: float, pose: np.ndarray, seen: np.ndarray,
                 now: float) -> np.ndarray:
        """Poses (n, 3) at `now` from poses (n, 3) captured at `stamp`: the commands sent
        over that interval replayed through the unicycle model (latency_kernel.predict)."""
        if not self.enabled or not now > stamp:
            return pose
        pose = np.asarray(pose, dtype=np.float64)
        if pose.shape != (self.n, 3):      # the compiled loop does not check its bounds
            raise ValueError(f"poses must have shape ({self.n}, 3), got {pose.shape}")
        out = np.empty((self.n, 3))
        self._predict(float(stamp), float(now), pose, self._times, self._v, self._w,
                      self._start, self._stop, out)
        return out
