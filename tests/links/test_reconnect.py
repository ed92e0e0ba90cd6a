"""A dropped connection is lost, retried with backoff and ready again, while another robot streams."""
from __future__ import annotations

import threading

import numpy as np

from link_support import THREADED, wait_until
from mitotiani.links import LinkManager, LinkState, RobotEntry
from mitotiani.robot import load_robot


def test_peer_closes_then_returns_and_the_other_robot_never_stops(peers):
    a, b = peers(telemetry_hz=50, robot_id=1), peers(telemetry_hz=50, robot_id=2)
    desc = load_robot()
    fleet = LinkManager([RobotEntry("a", a.url, 1, desc), RobotEntry("b", b.url, 2, desc)], settings=THREADED)
    fleet.connect_all(threaded=True)
    link_a, link_b = fleet["a"], fleet["b"]
    streaming = threading.Event()
    streaming.set()

    def control_loop():  # the run loop: one call per step, whatever state each link is in
        while streaming.is_set():
            fleet.send_wheel_speeds(np.array([[1.0, 1.0], [2.0, -2.0]]))
            streaming.wait(0.005)

    loop = threading.Thread(target=control_loop)
    loop.start()
    try:
        assert wait_until(lambda: len(b.setpoints) > 10 and len(a.setpoints) > 10)
        a.stop()  # the robot's port vanishes
        assert wait_until(lambda: link_a.state in (LinkState.LOST, LinkState.RECONNECTING))
        b_during_outage = len(b.setpoints)
        assert wait_until(lambda: link_a.counters.setpoints_not_ready > 5)
        assert wait_until(lambda: len(b.setpoints) > b_during_outage + 20)
        assert link_b.state == LinkState.READY
        a.restart()  # the robot comes back on the same port
        assert wait_until(lambda: link_a.state == LinkState.READY)
        a_after = len(a.setpoints)
        assert wait_until(lambda: len(a.setpoints) > a_after + 10)
    finally:
        streaming.clear()
        loop.join()
    assert link_a.counters.drops == 1 and link_a.counters.reconnects == 1
    assert link_b.counters.drops == 0
    changes = [(e.link, e.old, e.new) for e in fleet.drain_events()]
    a_states = [new for name, _, new in changes if name == "a"]
    ready_at = a_states.index(LinkState.READY)
    lost_at = a_states.index(LinkState.LOST)
    assert ready_at < lost_at
    after = a_states[lost_at:]
    assert after[0] == LinkState.LOST and after[1] == LinkState.RECONNECTING
    assert after[-2:] == [LinkState.HANDSHAKING, LinkState.READY]
    assert all(new != LinkState.LOST for name, _, new in changes if name == "b")
    fleet.close()
    assert wait_until(lambda: a.stops >= 1 and b.stops >= 1)  # close() stops the motors first
