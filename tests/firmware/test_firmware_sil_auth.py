"""Authenticated frames end to end on the SIL firmware (the C++ core) with the host's
Python signer (links/frame_auth.py): a hijacker that knows the public fingerprint but
not the key cannot move the robot, a replayed frame is refused and counted, and a host
with the wrong key is told so, naming the robot and where its key came from."""
import pytest

import mitotiani.protocol as proto
from mitotiani.links.errors import WrongKey
from mitotiani.links.robot_link import RobotLink
from sil_robot import SilRobot

KEY = bytes.fromhex("8f3a52c1d04e6b7a19e2c3d4f5061728")


def telemetry(robot: SilRobot) -> "proto.Telemetry":
    robot.advance(200_000)
    return [m for m in robot.read_frames() if isinstance(m, proto.Telemetry)][-1]


def test_a_second_client_with_the_public_fingerprint_but_no_key_cannot_move_the_robot(sil_lib):
    robot = SilRobot(sil_lib, 3, key=KEY)
    try:
        robot.handshake()
        robot.send(proto.Setpoint(left=4.0, right=4.0), seq=1)  # the owner drives it
        robot.advance(50_000)
        assert robot.outputs()[0] > 0
        # A second client on the same UART (any paired device can write to it): a hello
        # with the public fingerprint starts a new session, then setpoints without the key.
        robot.send_unsigned(proto.Hello(fingerprint=proto.FINGERPRINT), seq=7)
        robot.advance(1_000)
        for seq, mac in ((8, 0), (9, 0xDEADBEEF)):
            robot.send_unsigned(proto.Setpoint(left=-4.0, right=4.0, mac=mac), seq=seq)
        robot.advance(400_000)  # past the watchdog: the owner's session is gone too
        assert robot.outputs() == (0.0, 0.0)
        tm = telemetry(robot)
        assert tm.rx_bad_mac == 2 and tm.rx_replayed == 0
        assert not tm.status & proto.Status.MOTORS_ENABLED
    finally:
        robot.close()


def test_a_replayed_captured_frame_is_refused_and_counted(sil_lib):
    robot = SilRobot(sil_lib, 4, key=KEY)
    try:
        robot.handshake()
        captured = robot.send_unsigned(robot.signer.sign(proto.Setpoint(left=4.0, right=4.0), 1), seq=1)
        robot.advance(50_000)
        assert robot.outputs()[0] > 0
        robot.send(proto.Stop(), seq=2)
        robot.advance(20_000)
        assert robot.outputs() == (0.0, 0.0)
        assert robot.write(captured) == len(captured)  # an eavesdropper plays it back
        robot.advance(50_000)
        assert robot.outputs() == (0.0, 0.0)
        tm = telemetry(robot)
        assert (tm.rx_replayed, tm.rx_bad_mac) == (1, 0)
    finally:
        robot.close()


class SilPort:
    """A pyserial-like port onto one SIL robot (what RobotLink reads and writes)."""

    def __init__(self, robot: SilRobot):
        self.robot, self.is_open, self.timeout = robot, True, 0

    def write(self, data: bytes) -> int:
        return self.robot.write(bytes(data))

    def read(self, n: int) -> bytes:
        import ctypes
        buf = ctypes.create_string_buffer(n)
        got = self.robot.lib.mt_sil_uart_read(self.robot.h, buf, n)
        return buf.raw[:got]

    @property
    def in_waiting(self) -> int:
        return 0

    def close(self) -> None:
        self.is_open = False


@pytest.mark.parametrize("host_key", [bytes(16), KEY[::-1]])
def test_a_wrong_key_is_reported_naming_the_robot_and_the_keystore(sil_lib, host_key):
    robot = SilRobot(sil_lib, 5, key=KEY)
    clock = [0.0]
    link = RobotLink("sil://5", "r5", clock=lambda: clock[0], opener=lambda url, baud, timeout: SilPort(robot),
                     key=host_key, key_source="keystore /tmp/keys/lab.toml")

    def step():
        clock[0] += 0.01
        robot.advance(10_000)

    try:
        link.connect(step=step, timeout_s=2.0)
        with pytest.raises(WrongKey) as err:
            link.configure(proto.Config(kp=0.1, ki=1.0, kd=0.0, kff=0.05, max_wheel_speed=20.0,
                                        max_wheel_accel=100.0, watchdog_ms=300, telemetry_hz=20),
                           step=step, timeout_s=2.0)
        message = str(err.value)
        assert "r5" in message and "id 5" in message and "keystore /tmp/keys/lab.toml" in message
        assert host_key.hex() not in message and KEY.hex() not in message  # never a key in a message
    finally:
        link.close()
        robot.close()


def test_the_robots_own_key_configures_and_drives_it_through_the_link(sil_lib):
    robot = SilRobot(sil_lib, 6, key=KEY)
    clock = [0.0]
    link = RobotLink("sil://6", "r6", clock=lambda: clock[0], opener=lambda url, baud, timeout: SilPort(robot),
                     key=KEY, key_source="keystore /tmp/keys/lab.toml")

    def step():
        clock[0] += 0.01
        robot.advance(10_000)

    try:
        link.connect(step=step, timeout_s=2.0)
        link.configure(proto.Config(kp=0.1, ki=1.0, kd=0.0, kff=0.05, max_wheel_speed=20.0,
                                    max_wheel_accel=100.0, watchdog_ms=300, telemetry_hz=20),
                       step=step, timeout_s=2.0)
        for _ in range(300):  # past 255 frames: the counter's implicit high bits carry
            link.send_setpoint(4.0, 4.0)
            step()
        assert robot.outputs()[0] > 0
        link.poll()
        assert link.telemetry.rx_bad_mac == 0 and link.telemetry.rx_replayed == 0
    finally:
        link.close()
        robot.close()
