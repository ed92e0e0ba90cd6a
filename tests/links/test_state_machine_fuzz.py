"""Whatever happens to the robot and the line, in whatever order, the link never raises from
poll(), only takes the documented transitions, counts drops and reconnects truthfully, and
is ready again once the robot is back (lockstep, in-memory robot, simulated time)."""
from __future__ import annotations

from hypothesis import event, given, settings, strategies as st

from link_support import FAST, FakeClock
from fake_robot_peer import MemoryRobotPort, ScriptedRobot
from mitotiani.links import LinkState, RobotLink

S = LinkState
ALLOWED = {
    (S.CLOSED, S.CONNECTING), (S.CONNECTING, S.HANDSHAKING), (S.HANDSHAKING, S.READY),
    (S.READY, S.LOST), (S.HANDSHAKING, S.LOST), (S.LOST, S.RECONNECTING),
    (S.RECONNECTING, S.HANDSHAKING), (S.READY, S.HANDSHAKING),  # robot reset in place
    (S.READY, S.CLOSED), (S.LOST, S.CLOSED), (S.RECONNECTING, S.CLOSED), (S.HANDSHAKING, S.CLOSED),
}

actions = st.lists(st.one_of(
    st.tuples(st.just("advance"), st.floats(0.001, 0.8)),
    st.tuples(st.just("setpoint"), st.floats(-30, 30)),
    st.tuples(st.just("vanish"), st.none()),
    st.tuples(st.just("return"), st.none()),
    st.tuples(st.just("mute"), st.booleans()),
    st.tuples(st.just("reset"), st.none()),
    st.tuples(st.just("noise"), st.binary(max_size=60)),
), max_size=60)


def act(what: str, arg, clock: FakeClock, link: RobotLink, port: MemoryRobotPort,
        robot: ScriptedRobot) -> None:
    """One step of an `actions` script."""
    if what == "advance":
        clock.advance(arg)
    elif what == "setpoint":
        link.send_setpoint(arg, -arg)
    elif what == "vanish":
        port.vanished = True
    elif what == "return":
        port.vanished = False
    elif what == "mute":
        robot.script.mute = arg
    elif what == "reset":
        robot.reset_uptime()
    elif what == "noise":
        port.inject(arg)


@settings(max_examples=200, deadline=None)
@given(script=actions)
def test_any_sequence_of_faults_keeps_the_link_consistent_and_it_recovers(script):
    clock = FakeClock()
    robot = ScriptedRobot()
    port = MemoryRobotPort(robot)
    link = RobotLink("mem://robot", clock=clock, settings=FAST, opener=port.opener)
    link.connect(step=lambda: clock.advance(0.01))
    for what, arg in script:
        act(what, arg, clock, link, port, robot)
        link.poll()
        assert link.state in (S.READY, S.HANDSHAKING, S.LOST, S.RECONNECTING)
    # The robot comes back for good: within the backoff and handshake budget the link is ready.
    port.vanished = False
    robot.script.mute = False
    port.inject(b"\x00")  # end any half frame of noise
    budget = FAST.backoff_max_s + FAST.handshake_timeout_s * FAST.handshake_tries + 1.0
    deadline = clock() + budget * 2
    while link.state != S.READY and clock() < deadline:
        clock.advance(0.01)
        link.poll()
    assert link.state == S.READY

    changes = []
    while not link.events.empty():
        changes.append(link.events.get())
    for before, after in zip(changes, changes[1:]):
        assert after.old == before.new
    pairs = [(c.old, c.new) for c in changes]
    assert set(pairs) <= ALLOWED, set(pairs) - ALLOWED
    assert link.counters.drops == pairs.count((S.READY, S.LOST))
    # a reconnect is a return to ready after a drop; a robot reset re-handshakes without one
    returns, dropped = 0, False
    for old, new in pairs:
        dropped = dropped or (old, new) == (S.READY, S.LOST)
        if new == S.READY and dropped:
            returns, dropped = returns + 1, False
    assert link.counters.reconnects == returns
    assert link.counters.robot_resets == pairs.count((S.READY, S.HANDSHAKING))
    assert link.last_error is None
    event(f"drops={min(link.counters.drops, 3)} resets={min(link.counters.robot_resets, 2)}")
    link.close()
