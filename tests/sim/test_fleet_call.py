"""The SIL fleet call (one C call per period for every robot, mitotiani_sil_fleet.h) gives
exactly what the robot-by-robot calls give: the same bytes back, poses, tick counts and
receive-buffer losses, serially and from the thread pool, through lossy links, floods
(receive buffer overflow), bursts of replies and resets."""
from unittest import mock

import numpy as np
import serial
from hypothesis import HealthCheck, given, settings, strategies as st

from mitotiani import protocol as P
from mitotiani_sim import world as world_module
from mitotiani_sim.backends import fleet_run
from mitotiani_sim.link import LinkConfig
from mitotiani_sim.world import World

from .helpers import SetpointSigner

HELLO = P.encode(P.Hello(P.FINGERPRINT))


def _run(robot, seed: int, n: int, frames: list, fleet: bool, parallel: bool | None,
         link: LinkConfig):
    """Every byte each robot sent, the poses at every frame and each robot's stats."""
    patch = mock.patch.object(world_module, "_fleet_run", lambda *a: None) if not fleet else mock.MagicMock()
    with patch, World(np.c_[np.arange(n) * 0.4, np.zeros(n), np.zeros(n)], robot=robot, seed=seed,
                      link=link, parallel=parallel, names=[f"fc{i}" for i in range(n)]) as world:
        assert isinstance(world._fleet, fleet_run.FleetRun) == fleet
        ports = [serial.serial_for_url(world.port_url(i), timeout=0) for i in range(n)]
        signing = [SetpointSigner() for _ in range(n)]
        got, poses = [bytearray() for _ in range(n)], []
        for k, (i, action, speed) in enumerate(frames):
            if action == "reset":
                world.reset_robot(i % n)
            elif action == "hellos":                     # a burst: many replies at once
                ports[i % n].write(HELLO * 60)
            elif action == "junk":
                ports[i % n].write(bytes(range(256)) * 3)
            for j, (p, s) in enumerate(zip(ports, signing)):
                p.write(HELLO if k == 0 else s.setpoint(speed, -speed if j % 2 else speed, seq=k & 0xFF))
                data = p.read(1 << 16)
                s.read(data)
                got[j] += data
            world.advance(1 / 30)
            poses.append(world.poses())
        stats = [world.stats(i) for i in range(n)]
        return ([bytes(g) for g in got], np.array(poses),
                [(s.ticks, s.rx_overflow_bytes, s.to_robot.delivered, s.to_host.sent) for s in stats])


frame = st.tuples(st.integers(0, 3), st.sampled_from(["drive"] * 6 + ["reset", "hellos", "junk"]),
                  st.floats(-12.0, 12.0))


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**16), n=st.integers(1, 3), frames=st.lists(frame, min_size=5, max_size=40),
       fast=st.booleans(), lossy=st.booleans())
def test_the_fleet_call_gives_the_robot_by_robot_run(robot, seed, n, frames, fast, lossy):
    link = LinkConfig(baud=1_000_000 if fast else 38400, drop_prob=0.02 if lossy else 0.0,
                      corrupt_prob=0.01 if lossy else 0.0)
    frames = [(0, "drive", 0.0)] + frames
    ref = _run(robot, seed, n, frames, fleet=False, parallel=False, link=link)
    for parallel in (False, True):
        out = _run(robot, seed, n, frames, fleet=True, parallel=parallel, link=link)
        assert out[0] == ref[0]
        assert np.array_equal(out[1], ref[1])
        assert out[2] == ref[2]


def test_replies_beyond_the_transmit_buffer_arrive_whole(robot):
    """With an 8-byte transmit buffer every reply spills over it: the rest is read robot by
    robot, nothing lost or reordered."""
    frames = [(0, "drive", 0.0)] + [(0, "drive", 6.0)] * 20
    ref = _run(robot, 3, 2, frames, fleet=False, parallel=False, link=LinkConfig())
    with mock.patch.object(fleet_run, "UART_CAP", 8):
        out = _run(robot, 3, 2, frames, fleet=True, parallel=False, link=LinkConfig())
    assert out[0] == ref[0] and out[2] == ref[2] and np.array_equal(out[1], ref[1])
    kinds = {type(f.msg) for f in P.StreamDecoder().feed(out[0][0])}
    assert {P.Identity, P.Telemetry} <= kinds
