"""More than 256 setpoints lost on the way to a SIL robot put its replay counter 256 behind
the host's: every MAC fails from then on. The link sees rx_bad_mac climb with none of its
setpoints taken, says hello again (a new session, an event with the reason) and drives the
robot again. A robot that never took one of our MACs has another key: WrongKey, no re-hello."""
from __future__ import annotations

import pytest

from mitotiani.links import LinkState, RobotLink
from mitotiani.links.config_message import config_from_robot
from mitotiani.links.errors import WrongKey
from mitotiani.links.ports import open_port
from mitotiani.links.settings import LinkSettings
from mitotiani.robot import load_robot

world_mod = pytest.importorskip("mitotiani_sim.world")
FRAME_S = 1 / 30
KEY = bytes.fromhex("00112233445566778899aabbccddeeff")


class DroppingPort:
    """The host's port with its next `drop` writes (frames) lost on the radio."""

    def __init__(self, port):
        self.port, self.drop, self.dropped = port, 0, 0

    def write(self, data: bytes) -> int:
        if self.drop > 0:
            self.drop -= 1
            self.dropped += 1
            return len(data)
        return self.port.write(data)

    def __getattr__(self, name):
        return getattr(self.port, name)


def _world():
    from mitotiani.firmware.build import FirmwareBuildError
    try:
        return world_mod.World([[0, 0, 0]], names=["r"], robot_keys=[KEY], robot_ids=[4])
    except FirmwareBuildError as exc:
        pytest.skip(f"SIL firmware library does not build: {str(exc).splitlines()[0]}")


def _link(world, key: bytes) -> tuple[RobotLink, list]:
    ports = []

    def opener(url, baud, timeout):
        ports.append(DroppingPort(open_port(url, baud, timeout)))
        return ports[-1]
    link = RobotLink(world.port_url(0), "r", clock=world.now, settings=LinkSettings.for_robot(),
                     robot_id=4, opener=opener, key=key, key_source="key r (/keys/r.key)")
    return link, ports


def _drive(world, link, seconds: float, speed: float = 5.0) -> list:
    states = []
    for _ in range(int(round(seconds / FRAME_S))):
        link.send_setpoint(speed, speed)
        world.advance(FRAME_S)
        link.poll()
        states.append(link.state)
    return states


@pytest.mark.parametrize("lost", [100, 300, 700])
def test_after_more_than_256_lost_frames_the_link_starts_a_new_session(lost):
    with _world() as world:
        link, ports = _link(world, KEY)
        step = lambda: world.advance(0.01)  # noqa: E731
        link.connect(step=step)
        link.configure(config_from_robot(load_robot()), step=step)
        _drive(world, link, 1.0)
        session = int(link.identity.session)
        assert world.wheel_speeds()[0, 0] > 2.0
        while link.events.qsize():
            link.events.get()
        ports[-1].drop = lost
        while ports[-1].drop:                        # the robot's watchdog stops it meanwhile
            _drive(world, link, FRAME_S)
        assert link.state == LinkState.READY       # telemetry kept coming: not lost
        states = _drive(world, link, 3.0)
        changes = []
        while link.events.qsize():
            changes.append(link.events.get())
        rehello = [c for c in changes if c.new == LinkState.HANDSHAKING]
        assert states[-1] == LinkState.READY and link.counters.drops == 0
        if lost < 256:                               # the counter carried: same session
            assert not changes and int(link.identity.session) == session
        else:
            assert len(rehello) == 1 and "replay counter" in rehello[0].reason
            assert changes[-1].new == LinkState.READY and int(link.identity.session) != session
        assert link.config_outcome is not None and link.config_outcome.accepted
        assert world.wheel_speeds()[0, 0] > 2.0      # driven again under the new session
        link.close()


def test_a_robot_that_never_took_our_mac_fails_the_link_with_wrong_key():
    with _world() as world:
        link, _ = _link(world, bytes(16))
        link.connect(step=lambda: world.advance(0.01))
        states = _drive(world, link, 2.0)
        assert link.state == LinkState.FAILED and LinkState.HANDSHAKING not in states
        assert isinstance(link.last_error, WrongKey)
        assert "/keys/r.key" in str(link.last_error) and KEY.hex() not in str(link.last_error)
        link.close()
