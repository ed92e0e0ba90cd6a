"""The same scenarios, the same assertions, against the SIL library and the emulated AVR
(issue 6): the backend is the only parameter. Both run inside the simulator's world, so
the wheels are the simulator's plant (motor, gearbox, encoder) and the bytes cross its
link model on their way through the sim:// port."""
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mitotiani import protocol as P
from mitotiani.links.config_message import config_from_robot
from mitotiani_sim.world import World

from .host import Host, raw_config

ROBOT_ID = 7   # the conftest world's id: the identity must carry it, not a default


def test_handshake_replies_with_identity_and_fingerprint(world):
    host = Host(world)
    host.hello()
    host.run(0.3)
    (ident,) = host.messages(P.Identity)
    assert ident.accepted == 1
    assert ident.robot_id == ROBOT_ID
    assert ident.fingerprint == P.FINGERPRINT
    assert ident.protocol_version == P.PROTOCOL_VERSION
    tel = host.messages(P.Telemetry)
    assert tel and tel[-1].status & P.Status.HANDSHAKE_DONE


def test_wrong_fingerprint_is_refused_and_nothing_moves(world):
    host = Host(world)
    host.hello(fingerprint=P.FINGERPRINT ^ 0x5A5A0001)
    host.run(0.3)
    (ident,) = host.messages(P.Identity)
    assert ident.accepted == 0
    assert ident.fingerprint == P.FINGERPRINT      # the robot names its own schema
    host.run(1.0, setpoint=(10.0, 10.0))
    assert np.all(np.array(host.duty) == 0.0)
    assert np.all(np.abs(host.speed) < 1e-9)
    tel = host.messages(P.Telemetry)
    assert tel and not any(m.status & (P.Status.HANDSHAKE_DONE | P.Status.MOTORS_ENABLED) for m in tel)


def test_no_motion_before_a_handshake(world):
    host = Host(world)
    host.run(1.0, setpoint=(10.0, -10.0))
    assert np.all(np.array(host.duty) == 0.0)
    assert np.all(np.abs(host.speed) < 1e-9)


@pytest.mark.parametrize("target", [(12.0, -7.0), (-5.0, 15.0)])
def test_wheel_speed_step_settles_through_the_plant(world, target):
    host = Host(world)
    host.hello()
    host.run(0.3)
    host.run(2.5, setpoint=target)
    target = np.array(target)
    # The slew limit (120 rad/s^2) takes <= 0.13 s, the PI loop settles in ~0.3 s.
    settled = host.between(host.speed, 0.3 + 0.8, 2.8)
    assert np.max(np.abs(settled - target)) < 0.03 * np.abs(target).max()
    assert np.allclose(settled[-15:].mean(axis=0), target, rtol=0.01)
    early = host.between(host.speed, 0.3, 0.35)
    assert np.all(np.abs(early).max(axis=0) < 0.5 * np.abs(target))     # slewed, not a jump
    # Forward/reverse reach the plant as the sign of the duty (direction pin).
    assert np.all(np.sign(host.between(host.duty, 1.5, 2.8).mean(axis=0)) == np.sign(target))


def test_reversing_both_wheels_follows_the_new_setpoint(world):
    # Both direction pins flip (the right one is PB0, also Timer1's capture pin on the MCU).
    host = Host(world)
    host.hello()
    host.run(1.0, setpoint=(-6.0, -9.0))
    host.run(1.5, setpoint=(14.0, 8.0))
    host.run(1.5, setpoint=(-10.0, 5.0))
    assert np.all(np.abs(host.between(host.speed, 0.7, 1.0) - [-6.0, -9.0]) < 0.3)
    assert np.all(np.abs(host.between(host.speed, 2.0, 2.5) - [14.0, 8.0]) < 0.3)
    assert np.all(np.abs(host.between(host.speed, 3.5, 4.0) - [-10.0, 5.0]) < 0.3)


def test_config_accepted_then_applied(world, robot):
    host = Host(world)
    host.hello()
    host.run(0.2)
    cfg = config_from_robot(robot)
    cfg = P.Config(**{**cfg.__dict__, "telemetry_hz": 10})
    host.send(cfg)
    host.run(0.2)
    (reply,) = host.messages(P.ConfigReply)
    assert reply.result == P.ConfigResult.ACCEPTED
    host.run(2.0)
    tel = host.arrivals(P.Telemetry)
    recent = tel[tel > 0.6]
    assert 18 <= len(recent) <= 22                 # 10 Hz over ~2 s, no longer 20 Hz


@pytest.mark.parametrize("fields, result, index", [
    (dict(watchdog_ms=10), P.ConfigResult.OUT_OF_RANGE, 6),           # below 50 ms
    (dict(max_speed_mrad=50), P.ConfigResult.OUT_OF_RANGE, 4),        # 0.05 rad/s < 0.1
    (dict(kp=float("nan")), P.ConfigResult.NOT_FINITE, 0),
    (dict(kd=float("inf")), P.ConfigResult.NOT_FINITE, 2),
    # INCONSISTENT (telemetry over half the baud) cannot happen at 38400 baud with the
    # schema's 50 Hz cap; the firmware's own unit tests cover it at 9600.
])
def test_bad_config_is_rejected_by_field_and_the_old_one_kept(world, fields, result, index):
    host = Host(world)
    host.hello()
    host.run(0.2)
    host.send(raw_config(**fields, signer=host.signer))
    host.run(0.3)
    (reply,) = host.messages(P.ConfigReply)
    assert reply.result == result
    assert reply.field_index == index
    host.run(1.0, setpoint=(8.0, 8.0))             # still driving with the old gains
    assert np.all(np.abs(host.between(host.speed, 1.2, 1.5) - 8.0) < 0.3)
    tel = host.arrivals(P.Telemetry)
    assert 18 <= len(tel[tel > 0.5]) <= 22          # old 20 Hz telemetry


def test_watchdog_stops_the_motors_on_link_silence(world, robot):
    host = Host(world)
    host.hello()
    host.run(1.5, setpoint=(10.0, 10.0))
    last_sent = host.t[-1] - 1 / 30                # the last setpoint went out a frame ago
    assert np.all(np.abs(host.between(host.speed, 1.2, 1.5) - 10.0) < 0.3)
    host.run(1.0)                                  # silence
    watchdog = robot.link.watchdog_ms * 1e-3
    latency = world.links[0].config.latency_max_s
    duty = host.between(host.duty, last_sent + watchdog + latency + 0.02, 2.5)
    assert len(duty) and np.all(duty == 0.0)
    # Before the watchdog ran out the PID was still driving.
    assert np.all(np.abs(host.between(host.duty, last_sent, last_sent + 0.9 * watchdog)) > 0.05)
    late = host.messages(P.Telemetry, after=last_sent + watchdog + 0.1)
    assert late and all(m.status & P.Status.WATCHDOG_STOP for m in late)
    assert not any(m.status & P.Status.MOTORS_ENABLED for m in late)


def test_telemetry_contents_and_rate(world, robot):
    host = Host(world)
    host.hello()
    host.run(3.0, setpoint=(9.0, 4.0))
    tel = host.messages(P.Telemetry)
    ups = np.array([m.uptime_ms for m in tel])
    # 20 Hz: consecutive frames exactly 1000/20 ms apart on the firmware clock, none lost.
    assert np.all(np.diff(ups) == 1000 // robot.link.telemetry_hz)
    assert abs(len(tel) - 3.0 * robot.link.telemetry_hz) <= 2
    seqs = [m.last_setpoint_seq for m in tel[-5:]]
    assert all(0 < s <= host.seq for s in seqs)
    # Encoder counts and speeds agree with the plant at the firmware's own time stamps.
    t, angle = np.array(host.t), np.array(host.angle)
    rad_per_count = robot.encoder.rad_per_count
    late = [m for m in tel if m.uptime_ms > 1500]
    for m in late:
        for k, count in enumerate((m.enc_left, m.enc_right)):
            assert abs(count * rad_per_count - np.interp(m.uptime_ms * 1e-3, t, angle[:, k])) <= 3 * rad_per_count
    speeds = np.array([[m.speed_left, m.speed_right] for m in late])
    np.testing.assert_allclose(speeds.mean(axis=0), [9.0, 4.0], rtol=0.02)
    duties = np.array([[m.duty_left, m.duty_right] for m in late])
    assert np.all(duties > 0) and np.all(duties <= 1)
    assert all(m.status & P.Status.MOTORS_ENABLED for m in late)
    assert not any(m.status & (P.Status.ENCODER_FAULT_LEFT | P.Status.ENCODER_FAULT_RIGHT) for m in tel)
    assert all(m.loop_overruns == 0 for m in tel)


def test_control_ticks_run_at_the_pid_rate(world, robot):
    host = Host(world)
    host.hello()
    host.run(2.0, setpoint=(5.0, 5.0))
    ticks = world.stats(0).ticks
    assert abs(ticks - 2.0 * robot.pid.rate_hz) <= 2


_garbage = st.lists(st.binary(min_size=1, max_size=24).map(lambda b: b.replace(b"\0", b"\1") + b"\0"),
                    min_size=1, max_size=6).map(b"".join)


@pytest.mark.parametrize("backend_name", ["sil", "pil"])
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(garbage=_garbage)
def test_garbage_on_the_line_is_counted_and_moves_nothing(robot, backend_name, garbage):
    oracle = P.StreamDecoder()
    assume(not oracle.feed(garbage))               # not an accidentally valid frame
    expected = {r: oracle.rejected.get(r, 0) for r in P.Reject}
    with World([[0, 0, 0]], robot=robot, names=[f"garbage-{backend_name}"], backend=backend_name) as world:
        host = Host(world)
        host.send(garbage)
        host.run(0.3)
        host.hello()
        host.run(0.3)
        host.send(garbage)
        host.run(0.4)
        assert np.all(np.array(host.duty) == 0.0)
        (ident,) = host.messages(P.Identity)       # the line resynchronised on the hello
        assert ident.accepted == 1
        last = host.messages(P.Telemetry)[-1]
        counted = {P.Reject.BAD_COBS: last.rx_bad_cobs, P.Reject.BAD_LENGTH: last.rx_bad_length,
                   P.Reject.BAD_CRC: last.rx_bad_crc, P.Reject.UNKNOWN_ID: last.rx_unknown_id,
                   P.Reject.BAD_VERSION: last.rx_bad_version}
        assert counted == {r: 2 * n for r, n in expected.items()}   # as the host's decoder counts
        assert not last.status & P.Status.MOTORS_ENABLED


def test_reset_stops_the_robot_until_a_new_handshake(world):
    host = Host(world)
    host.hello()
    host.run(1.5, setpoint=(8.0, 8.0))
    world.reset_robot(0)
    host.run(1.0, setpoint=(8.0, 8.0))                 # setpoints alone do not restart it
    assert np.all(np.abs(host.between(host.speed, 2.2, 2.5)) < 0.05)
    host.hello()
    host.run(1.5, setpoint=(8.0, 8.0))
    assert np.all(np.abs(host.between(host.speed, 3.6, 4.0) - 8.0) < 0.2)
    # The wheels stopped wherever they were; the firmware starts from the pins' levels, so
    # no illegal transition and no backwards count after the reset.
    after = [(when, m) for when, m in host.received if isinstance(m, P.Telemetry) and when > 1.6]
    faults = P.Status.ENCODER_FAULT_LEFT | P.Status.ENCODER_FAULT_RIGHT
    assert after and not any(m.status & faults for _, m in after)
    assert min(min(m.enc_left, m.enc_right) for _, m in after) >= 0
    restarted = [m for _, m in after if m.uptime_ms < 1000]
    assert restarted                                   # its clock restarted at the reset
