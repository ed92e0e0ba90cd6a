"""RTT from echoed setpoint seqs and from ping/pong, on the injected clock; loss counters."""
from __future__ import annotations

import dataclasses

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from link_support import FAST, poll_until
from mitotiani.links import LinkState, RobotLink

# Pings only when the link becomes ready, so that every frame is one the test asked for.
QUIET = dataclasses.replace(FAST, ping_interval_s=10.0, silence_timeout_s=20.0)


def ready_link(peer, clock, settings=FAST) -> RobotLink:
    link = RobotLink(peer.url, clock=clock, settings=settings)
    link.open()
    assert poll_until(link, lambda: link.state == LinkState.READY)
    return link


def stream(link, clock, steps: int, dt: float) -> None:
    """Lockstep: each step advances simulated time, sends one setpoint, waits for its telemetry."""
    for _ in range(steps):
        clock.advance(dt)
        before = link.counters.telemetry_received
        assert link.send_setpoint(0.5, -0.5) is not None
        assert poll_until(link, lambda: link.counters.telemetry_received > before)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lag=st.integers(min_value=0, max_value=5), dt=st.sampled_from([0.01, 1 / 30, 0.05]))
def test_echo_rtt_equals_the_peers_lag_in_simulated_time_across_seq_wrap(peers, clock, lag, dt):
    peer = peers(echo_lag=lag)
    link = ready_link(peer, clock)
    stream(link, clock, 300, dt)  # more than 256 setpoints: the one-byte seq wraps
    echo = link.rtt.echo_summary()
    # The peer echoes the setpoint sent `lag` steps before the current one.
    assert link.counters.setpoints_echoed == 300 - lag
    assert echo.count == min(300 - lag, FAST.rtt_window)
    assert echo.median_s == pytest.approx(lag * dt, abs=1e-9)
    assert echo.p95_s == pytest.approx(lag * dt, abs=1e-9)
    assert link.counters.setpoints_sent == 300
    assert link.counters.setpoints_unechoed == 300 - link.counters.setpoints_echoed
    link.close()
    peer.stop()


def test_ping_rtt_is_the_simulated_time_between_ping_and_pong(peers, clock):
    peer = peers()
    link = ready_link(peer, clock, QUIET)
    assert poll_until(link, lambda: link.counters.pongs_received == 1)  # the ping sent on ready
    for delay in (0.020, 0.035, 0.050):
        before = link.counters.pongs_received
        link.ping()
        clock.advance(delay)
        assert poll_until(link, lambda: link.counters.pongs_received > before)
    assert list(link.rtt.ping)[1:] == pytest.approx([0.020, 0.035, 0.050], abs=1e-9)
    assert link.rtt.ping_summary().last_s == pytest.approx(0.050, abs=1e-9)
    link.close()


def test_gaps_in_the_robots_frame_seq_are_counted_as_missing(peers, clock):
    peer = peers(skip_tx_seq_every=4)
    link = ready_link(peer, clock, QUIET)
    assert poll_until(link, lambda: link.counters.pongs_received == 1)  # the ping sent on ready
    stream(link, clock, 40, 0.02)
    # identity, pong and 40 telemetry frames; before every 4th the peer skipped one seq number
    assert peer.frames_sent == 42
    assert link.counters.rx_frames_missing == 42 // 4
    link.close()


def test_a_robot_that_goes_silent_is_lost_after_the_silence_timeout(peers, clock):
    peer = peers()
    link = ready_link(peer, clock)
    link.send_setpoint(0.0, 0.0)
    assert poll_until(link, lambda: link.counters.telemetry_received == 1)
    peer.script.mute = True
    clock.advance(FAST.silence_timeout_s * 0.9)
    link.poll()
    assert link.state == LinkState.READY
    clock.advance(FAST.silence_timeout_s * 0.2)
    link.poll()
    assert link.state == LinkState.LOST
    assert link.counters.drops == 1
    assert "no frame" in str(link.last_error)
    # The robot answers again: the link reconnects after its backoff, on the injected clock.
    peer.script.mute = False
    clock.advance(FAST.backoff_initial_s)
    assert poll_until(link, lambda: link.state == LinkState.READY)
    assert link.counters.reconnects == 1
    link.close()


def test_a_robot_reset_behind_a_live_radio_link_is_handshaken_again(peers, clock):
    peer = peers()
    link = ready_link(peer, clock)
    stream(link, clock, 3, 0.02)
    hellos = peer.hellos
    peer.reset_uptime()
    link.send_setpoint(0.0, 0.0)  # the reset robot still answers with telemetry
    assert poll_until(link, lambda: link.counters.robot_resets == 1)
    assert poll_until(link, lambda: link.state == LinkState.READY)
    assert peer.hellos == hellos + 1
    link.close()


def test_setpoints_while_not_ready_are_counted_not_sent(clock):
    link = RobotLink("loop://", clock=clock)
    assert link.send_setpoint(1.0, 1.0) is None
    assert link.counters.setpoints_not_ready == 1
    assert link.counters.setpoints_sent == 0
