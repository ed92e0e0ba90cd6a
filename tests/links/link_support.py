"""Helpers shared by the link tests (a module of its own: `from conftest import` breaks
when pytest collects several test folders, each with a conftest, in one run)."""
from __future__ import annotations

import dataclasses
import time

from mitotiani.links import LinkSettings

# Short timeouts keep the threaded tests quick; the logic is the same as with the defaults.
FAST = LinkSettings(handshake_timeout_s=0.2, handshake_tries=3, silence_timeout_s=0.5,
                    ping_interval_s=0.1, backoff_initial_s=0.02, backoff_max_s=0.1,
                    read_block_s=0.01, config_timeout_s=1.0)

# Threaded tests on a loaded machine: a healthy link must not look silent because the test
# process was descheduled; drops there come from closed sockets, detected at once.
THREADED = dataclasses.replace(FAST, silence_timeout_s=3.0)


class FakeClock:
    """Simulated time: moves only when the test says so."""

    def __init__(self, t: float = 0.0):
        self.t = t

    def __call__(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt


def breathe() -> None:
    """The `step` of a lockstep wait whose clock stays frozen: let the peer threads run."""
    time.sleep(0.0002)


def poll_until(link_or_fleet, predicate, wall_timeout_s: float = 5.0) -> bool:
    """Lockstep helper: poll without moving the link's clock until the bytes have arrived.

    The wall-time bound only stops a broken test; nothing is asserted about wall time.
    """
    deadline = time.monotonic() + wall_timeout_s
    while time.monotonic() < deadline:
        link_or_fleet.poll()
        if predicate():
            return True
        time.sleep(0.0005)
    return predicate()


def wait_until(predicate, wall_timeout_s: float = 5.0) -> bool:
    """Threaded helper: wait for the reader threads to bring the link to a state."""
    deadline = time.monotonic() + wall_timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.002)
    return predicate()
