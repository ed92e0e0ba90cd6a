"""Real-time mode: the socket bridge for a host in another process, and in-process pacing."""
import time

import numpy as np
import serial

from mitotiani import protocol as P
from mitotiani_sim.bridge import SocketBridge
from mitotiani_sim.world import World

from .helpers import SetpointSigner


def test_robot_over_socket_url_handshakes_and_drives(robot):
    with World([[0, 0, 0]], robot=robot, names=["tcp0"]) as world:
        bridge = SocketBridge(world, base_port=0).start()
        try:
            port = serial.serial_for_url(bridge.urls()[0], timeout=0.05)
            port.write(P.encode(P.Hello(P.FINGERPRINT)))
            signing, frames, seq = SetpointSigner(), [], 0
            # Stream at ~30 Hz until the robot is at speed; the deadline only guards a hang
            # (a loaded machine slows the wall clock's share of the simulation, not its result).
            t_end, sim_start = time.monotonic() + 20.0, world.now()
            while time.monotonic() < t_end:
                seq = (seq + 1) & 0xFF
                port.write(signing.setpoint(6.0, 6.0, seq=seq))
                frames += signing.read(port.read(4096))
                with world.lock:
                    speeds, sim_t = world.wheel_speeds(), world.now()
                if sim_t - sim_start > 1.5 and any(isinstance(f.msg, P.Telemetry) for f in frames):
                    break
                time.sleep(1 / 30)
            port.close()
        finally:
            bridge.stop()
    kinds = {type(f.msg) for f in frames}
    assert P.Identity in kinds and P.Telemetry in kinds
    assert np.allclose(speeds, 6.0, atol=0.3)


def test_realtime_world_never_runs_ahead_of_the_wall_clock(robot):
    with World([[0, 0, 0]], robot=robot, names=["rt0"], realtime=True, rate=2.0) as world:
        start = time.monotonic()
        for _ in range(10):
            world.advance(0.05)
            # simulated time may lag the wall clock (x rate), never lead it
            assert world.now() <= (time.monotonic() - start) * 2.0 + 1e-3
