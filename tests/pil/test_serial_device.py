"""An emulated AVR reached like a real robot from outside the world: over TCP through the
simulator's socket bridge (pyserial socket://), and as a /dev/pts/N device through the pty
relay, with the same protocol bytes a robot on /dev/rfcomm0 would see."""
import time

import pytest
import serial

from mitotiani import protocol as P
from mitotiani.robot import load_robot
from mitotiani_sim.bridge import SocketBridge
from mitotiani_sim.pil.pty_relay import PtyRelay, parse_socket_url
from mitotiani_sim.world import World


@pytest.fixture
def bridged_pil():
    with World([[0, 0, 0]], robot=load_robot(), names=["pil-served"], backend="pil", robot_ids=[5]) as world:
        bridge = SocketBridge(world, base_port=0).start()
        try:
            yield bridge.urls()[0]
        finally:
            bridge.stop()


def handshake(port: serial.SerialBase, dec: P.StreamDecoder | None = None,
              timeout_s: float = 5.0) -> P.Identity:
    dec = dec if dec is not None else P.StreamDecoder()
    deadline = time.monotonic() + timeout_s
    last_hello = 0.0
    while time.monotonic() < deadline:
        if time.monotonic() - last_hello > 0.5:          # the MCU may still be booting: retry
            port.write(P.encode(P.Hello(P.FINGERPRINT)))
            last_hello = time.monotonic()
        for frame in dec.feed(port.read(4096)):
            if isinstance(frame.msg, P.Identity):
                return frame.msg
    raise AssertionError("no identity within the timeout")


def test_pil_robot_over_the_socket_bridge(bridged_pil):
    with serial.serial_for_url(bridged_pil, timeout=0.05) as port:
        ident = handshake(port)
    assert ident.robot_id == 5 and ident.accepted == 1


def test_pil_robot_as_a_pty_device(bridged_pil):
    with PtyRelay(bridged_pil) as relay:
        assert relay.path.startswith("/dev/pts/")
        with serial.Serial(relay.path, baudrate=load_robot().link.baud, timeout=0.05) as port:
            dec = P.StreamDecoder()                      # one decoder for the whole stream
            ident = handshake(port, dec)
            assert ident.robot_id == 5 and ident.fingerprint == P.FINGERPRINT
            # Binary-safe: zero bytes and 0x0A/0x0D cross the raw pty unchanged, so telemetry
            # frames decode without errors. (Opening a port may start in the middle of a frame:
            # count from the handshake on.)
            ok0, bad0 = dec.frames_ok, sum(dec.rejected.values())
            t_end = time.monotonic() + 0.6
            while time.monotonic() < t_end:
                dec.feed(port.read(4096))
            assert dec.frames_ok - ok0 >= 3
            assert sum(dec.rejected.values()) == bad0


@pytest.mark.parametrize("url", ["tcp://127.0.0.1:7001", "socket://127.0.0.1", "/dev/rfcomm0"])
def test_relay_urls_are_checked(url):
    with pytest.raises(ValueError, match="socket://"):
        parse_socket_url(url)


def test_relay_without_a_bridge_says_what_to_start():
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()                                            # a port with no one listening
    with pytest.raises(ConnectionError, match="mitotiani_sim.bridge"):
        PtyRelay(f"socket://127.0.0.1:{port}")
