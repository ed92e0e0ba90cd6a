"""A ready link's poll takes a shorter path (RobotLink._poll_ready) than the full state
machine (_step); whatever the robot and the line do, a link polled that way ends in the
same state, with the same counters, telemetry, events and bytes sent, as one that always
takes the full machine."""
from __future__ import annotations

import dataclasses

from hypothesis import given, settings

from link_support import FAST, FakeClock
from fake_robot_peer import MemoryRobotPort, ScriptedRobot
from mitotiani.links import RobotLink
from test_state_machine_fuzz import act, actions


class _FullMachine(RobotLink):
    def poll(self) -> int:
        return self._step(blocking=False)


def _run(link_type, script):
    clock = FakeClock()
    robot = ScriptedRobot()
    port = MemoryRobotPort(robot)
    link = link_type("mem://robot", clock=clock, settings=FAST, opener=port.opener)
    link.connect(step=lambda: clock.advance(0.01))
    polled = []
    for what, arg in script:
        act(what, arg, clock, link, port, robot)
        polled.append((link.poll(), link.state))
    events = []
    while not link.events.empty():
        e = link.events.get()
        events.append((e.old, e.new, e.time_s, e.reason))
    return (polled, events, dataclasses.asdict(link.counters), link.telemetry,
            list(link.rtt.echo), list(link.rtt.ping), str(link.last_error))


@settings(max_examples=150, deadline=None)
@given(script=actions)
def test_the_ready_fast_path_is_the_full_state_machine(script):
    assert _run(RobotLink, script) == _run(_FullMachine, script)
