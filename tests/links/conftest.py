"""Fixtures for the link tests: a settable clock and scripted robot peers."""
from __future__ import annotations

import pytest

from fake_robot_peer import FakeRobotPeer, Script
from link_support import FakeClock


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock(100.0)


@pytest.fixture
def peers():
    started: list[FakeRobotPeer] = []

    def make(**script) -> FakeRobotPeer:
        peer = FakeRobotPeer(Script(**script)).start()
        started.append(peer)
        return peer

    yield make
    for peer in started:
        peer.stop()
