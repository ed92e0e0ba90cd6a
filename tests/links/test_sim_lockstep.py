"""The fleet in lockstep with the simulated firmware (SIL) over sim:// ports: handshake,
config, streaming, RTT against the link model's latency, and a radio outage on one robot."""
from __future__ import annotations

import numpy as np
import pytest

from mitotiani.links import LinkManager, LinkState, RobotEntry
from mitotiani.robot import load_robot

world_mod = pytest.importorskip("mitotiani_sim.world")
link_mod = pytest.importorskip("mitotiani_sim.link")
FRAME_S = 1 / 30  # the camera period that drives a lockstep run


def make_world(**kw):
    from mitotiani.firmware.build import FirmwareBuildError
    try:
        return world_mod.World(**kw)
    except FirmwareBuildError as exc:  # the firmware is built from source on first use
        pytest.skip(f"SIL firmware library does not build: {str(exc).splitlines()[0]}")


def test_streaming_rtt_and_an_outage_that_only_one_robot_sees():
    desc = load_robot()
    latency = link_mod.LinkConfig()
    outage = (2.0, 3.5)
    world = make_world(initial_poses=[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]], names=["a", "b"], seed=3,
                       link=[latency, link_mod.LinkConfig(outages=(outage,))])
    with world:
        robots = [RobotEntry(n, world.port_url(i), i, desc) for i, n in enumerate(["a", "b"])]
        fleet = LinkManager(robots, clock=world.now)
        step = lambda: world.advance(0.005)
        fleet.connect_all(step=step)
        fleet.configure_all(step=step)
        wheels = np.array([[6.0, 6.0], [4.0, -4.0]])
        b_states = []
        while world.now() < 7.0:
            world.advance(FRAME_S)
            fleet.poll()
            fleet.send_wheel_speeds(wheels)
            b_states.append(fleet["b"].state)
        a, b = fleet["a"], fleet["b"]
        assert a.counters.drops == 0 and a.state == LinkState.READY
        # Echo RTT: two radio latencies, plus up to one telemetry period and one frame of polling.
        echo = a.rtt.echo_summary()
        lo = 2 * latency.latency_min_s
        hi = 2 * latency.latency_max_s + 1 / desc.link.telemetry_hz + FRAME_S
        assert echo.count > 50 and lo <= echo.median_s <= hi
        ping = a.rtt.ping_summary()
        assert ping.count >= 5 and lo <= ping.median_s <= 2 * latency.latency_max_s + FRAME_S + 0.01
        assert sum(a.counters.rejected.values()) == 0 and a.counters.rx_frames_missing == 0
        # b went lost in its outage and came back, re-configured, without touching a.
        assert LinkState.LOST in b_states and b.state == LinkState.READY
        assert b.counters.drops == 1 and b.counters.reconnects == 1
        assert b.config_outcome is not None and b.config_outcome.accepted
        speeds = np.array([[a.telemetry.speed_left, a.telemetry.speed_right],
                           [b.telemetry.speed_left, b.telemetry.speed_right]])
        np.testing.assert_allclose(speeds, wheels, atol=0.3)
        fleet.close()


def test_a_firmware_reset_is_noticed_handshaken_and_reconfigured_in_place():
    desc = load_robot()
    world = make_world(initial_poses=[[0.0, 0.0, 0.0]], names=["solo"], seed=5)
    with world:
        fleet = LinkManager([RobotEntry("solo", world.port_url(0), 0, desc)], clock=world.now)
        step = lambda: world.advance(0.005)
        fleet.connect_all(step=step)
        fleet.configure_all(step=step)
        link = fleet["solo"]
        sent_before = link.counters.setpoints_sent
        reset_done = False
        while world.now() < 4.0:
            world.advance(FRAME_S)
            fleet.poll()
            fleet.send_wheel_speeds(np.array([[5.0, 5.0]]))
            if not reset_done and world.now() >= 1.5:
                world.reset_robot(0)  # brown-out: the firmware restarts, the radio stays up
                reset_done = True
        assert link.counters.robot_resets == 1
        assert link.counters.drops == 0  # handshaken again in place, not dropped
        assert link.state == LinkState.READY and link.config_outcome.accepted
        assert link.counters.setpoints_sent > sent_before
        assert link.telemetry.speed_left == pytest.approx(5.0, abs=0.3)
        fleet.close()
