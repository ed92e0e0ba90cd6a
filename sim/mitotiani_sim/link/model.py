"""A serial-over-Bluetooth byte link, in simulated time, deterministic from a seed.

Each direction is a `Channel`: bytes leave one after another at the baud rate (10 bits per
byte: start, 8 data, stop), each write then takes a Bluetooth latency drawn uniformly from
[latency_min, latency_max] (SPP packets are delivered in order, so a short latency never
overtakes an earlier, longer one), and may lose or corrupt single bytes. During an outage
[t0, t1) every byte that would leave is lost (the radio link is down)."""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class LinkConfig:
    baud: int = 38400
    latency_min_s: float = 0.025
    latency_max_s: float = 0.040
    drop_prob: float = 0.0          # per byte
    corrupt_prob: float = 0.0       # per byte: one random bit flipped
    outages: tuple[tuple[float, float], ...] = ()   # (t0, t1) in simulated seconds
    bits_per_byte: int = 10

    def __post_init__(self):
        if not (isinstance(self.baud, int) and self.baud > 0):
            raise ValueError(f"link baud must be a positive integer, got {self.baud!r}")
        if not 0 <= self.latency_min_s <= self.latency_max_s < 10:
            raise ValueError(f"link latency must satisfy 0 <= min <= max < 10 s, got "
                             f"[{self.latency_min_s}, {self.latency_max_s}]")
        for name in ("drop_prob", "corrupt_prob"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"link {name} must be a probability in [0, 1], got {p!r}")
        for t0, t1 in self.outages:
            if not (math.isfinite(t0) and math.isfinite(t1) and 0 <= t0 < t1):
                raise ValueError(f"link outage ({t0}, {t1}) must have 0 <= t0 < t1 (seconds)")

    @property
    def byte_time_s(self) -> float:
        return self.bits_per_byte / self.baud

    def down(self, t: np.ndarray) -> np.ndarray:
        mask = np.zeros(np.shape(t), dtype=bool)
        for t0, t1 in self.outages:
            mask |= (t >= t0) & (t < t1)
        return mask


@dataclass
class ChannelStats:
    sent: int = 0
    delivered: int = 0
    dropped: int = 0
    lost_in_outage: int = 0
    corrupted: int = 0


LATENCY_BLOCK = 256


class Channel:
    """One direction of a link.

    Queued bytes are kept per write as (base, byte_time, floor, index, data): kept byte j
    arrives at max(base + index[j] * byte_time, floor), index None meaning 0, 1, 2, ...
    (nothing lost). That closed form keeps a write and a read O(1) numpy-free in the usual
    lossless case, which matters: the world reads every link every control period."""

    def __init__(self, config: LinkConfig, rng: np.random.Generator):
        self.config = config
        self.rng = rng
        self.stats = ChannelStats()
        self._line_free = 0.0          # when the sender's UART has sent its last queued byte
        self._last_arrival = 0.0
        self._queue: deque = deque()
        # When the first queued byte arrives (inf: none queued), kept up to date by send and
        # receive: the world asks every link every control period.
        self.next_arrival_s = math.inf
        # Latencies drawn LATENCY_BLOCK at a time: the same values, in the same order, as
        # one draw per write, as long as nothing else draws from this generator (lossless
        # links); a lossy link interleaves its loss draws and so draws one at a time.
        self._latencies: list[float] = []
        self._lossless = not (config.outages or config.drop_prob or config.corrupt_prob)
        self._bt = config.byte_time_s
        self.send = self._send_lossless if self._lossless else self._send_lossy

    def backlog_s(self, t: float) -> float:
        """How long bytes written at t would wait for the sender's UART (baud limit)."""
        return max(0.0, self._line_free - t)

    def send(self, data: bytes, t: float) -> None:
        """Queue bytes written at simulated time t. (Each channel binds the one of
        _send_lossless, _send_lossy its config needs as `send`: a call less per write.)"""
        (self._send_lossless if self._lossless else self._send_lossy)(data, t)

    def _latency(self) -> float:
        if not self._latencies:
            self._draw_latencies()
        return self._latencies.pop()

    def _draw_latencies(self) -> None:
        cfg = self.config
        block = self.rng.uniform(cfg.latency_min_s, cfg.latency_max_s, LATENCY_BLOCK)
        self._latencies = block[::-1].tolist()       # pop() from the end = draw order

    def _send_lossless(self, data: bytes, t: float) -> None:
        """The usual case, on the hot path of every write: plain float arithmetic."""
        n = len(data)
        if n == 0:
            return
        bt = self._bt
        self.stats.sent += n
        line_free = self._line_free
        first = (t if t > line_free else line_free) + bt    # on the air after one byte time
        self._line_free = first + (n - 1) * bt
        if not self._latencies:                             # _latency(), inlined
            self._draw_latencies()
        base = first + self._latencies.pop()
        floor = self._last_arrival
        last = base + (n - 1) * bt
        self._last_arrival = last if last > floor else floor
        if not self._queue:
            self.next_arrival_s = base if base > floor else floor
        self._queue.append((base, bt, floor, None, data if type(data) is bytes else bytes(data)))

    def _send_lossy(self, data: bytes, t: float) -> None:
        n = len(data)
        if n == 0:
            return
        cfg = self.config
        bt = cfg.byte_time_s
        self.stats.sent += n
        first = max(t, self._line_free) + bt          # the first byte is on the air after one byte time
        self._line_free = first + (n - 1) * bt
        index = None
        if cfg.outages or cfg.drop_prob:
            keep = np.ones(n, dtype=bool)
            if cfg.outages:
                keep &= ~cfg.down(first + bt * np.arange(n))
                self.stats.lost_in_outage += int(n - keep.sum())
            if cfg.drop_prob:
                dropped = (self.rng.random(n) < cfg.drop_prob) & keep
                self.stats.dropped += int(dropped.sum())
                keep &= ~dropped
            if not keep.all():
                index = np.flatnonzero(keep)
                data = bytes(np.frombuffer(data, dtype=np.uint8)[keep])
                if not data:
                    return
        if cfg.corrupt_prob:
            flip = self.rng.random(len(data)) < cfg.corrupt_prob
            if flip.any():
                payload = np.frombuffer(data, dtype=np.uint8).copy()
                payload[flip] ^= (1 << self.rng.integers(0, 8, int(flip.sum()))).astype(np.uint8)
                data = payload.tobytes()
                self.stats.corrupted += int(flip.sum())
        base = first + self.rng.uniform(cfg.latency_min_s, cfg.latency_max_s)
        floor = self._last_arrival
        last_index = (n - 1) if index is None else int(index[-1])
        self._last_arrival = max(base + last_index * bt, floor)
        self._queue.append((base, bt, floor, index, bytes(data)))
        if len(self._queue) == 1:
            self._update_next()

    def next_arrival(self) -> float:
        """Simulated time of the next byte to arrive (inf when none is on its way)."""
        return self.next_arrival_s

    def _update_next(self) -> None:
        if not self._queue:
            self.next_arrival_s = math.inf
            return
        base, bt, floor, index, _ = self._queue[0]
        self.next_arrival_s = max(base + (0 if index is None else int(index[0])) * bt, floor)

    def receive(self, t: float) -> bytes:
        """Every byte that has arrived by simulated time t (and not been received yet)."""
        if self.next_arrival_s > t:      # also when nothing is queued
            return b""
        # The usual case: the first write has arrived whole and the next (if any) not begun
        # to: _receive_queued's own tests, inlined, so that both give the same bytes.
        q = self._queue
        base, bt, floor, index, data = q[0]
        if index is None and floor <= t and base <= t and (t - base) / bt >= len(data) - 1:
            if len(q) == 1:
                q.clear()
                self.next_arrival_s = math.inf
                self.stats.delivered += len(data)
                return data
            base, bt, floor, index, _ = q[1]
            if floor > t or base > t:
                q.popleft()
                self.next_arrival_s = max(base + (0 if index is None else int(index[0])) * bt, floor)
                self.stats.delivered += len(data)
                return data
        return self._receive_queued(t)

    def _receive_queued(self, t: float) -> bytes:
        """receive() in general: any number of writes, arrived in part or whole, lossy."""
        q = self._queue
        got = None                        # one write, as a rule: no list, no join
        more = []
        while q:
            base, bt, floor, index, data = q[0]
            if floor > t or base > t:
                break
            # kept bytes with base + idx * bt <= t have arrived
            reach = (t - base) / bt
            k = min(len(data), int(reach) + 1) if index is None else int(np.searchsorted(index, reach, side="right"))
            whole = k >= len(data)
            if whole:
                q.popleft()
            elif k:
                rest = None if index is None else index[k:]
                q[0] = (base + (k * bt if index is None else 0.0), bt, floor, rest, data[k:])
                data = data[:k]
            else:
                break
            if got is None:
                got = data
            else:
                more.append(data)
            if not whole:
                break
        if got is None:
            return b""
        if more:
            got = b"".join([got, *more])
        if q:
            base, bt, floor, index, _ = q[0]
            self.next_arrival_s = max(base + (0 if index is None else int(index[0])) * bt, floor)
        else:
            self.next_arrival_s = math.inf
        self.stats.delivered += len(got)
        return got


@dataclass
class Link:
    """Both directions of one robot's link."""

    config: LinkConfig
    seed: int | np.random.SeedSequence = 0
    to_robot: Channel = field(init=False)
    to_host: Channel = field(init=False)

    def __post_init__(self):
        ss = self.seed if isinstance(self.seed, np.random.SeedSequence) else np.random.SeedSequence(self.seed)
        a, b = ss.spawn(2)
        self.to_robot = Channel(self.config, np.random.default_rng(a))
        self.to_host = Channel(self.config, np.random.default_rng(b))
