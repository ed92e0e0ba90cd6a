"""The SIL library through its C ABI: loads with ctypes, several robots per process,
handshake, motion gating, closed loop on a simple wheel model, hostile bytes."""
import math

import mitotiani.protocol as proto
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from mitotiani.robot import load_robot
from mitotiani_sim.plant import edges_between

from sil_robot import SilRobot


@pytest.fixture
def robot(sil_lib):
    r = SilRobot(sil_lib, robot_id=3)
    yield r
    r.close()


def test_abi_version_is_the_documented_one(sil_lib):
    assert sil_lib.mt_sil_abi_version() == 1


def test_handshake_returns_identity_with_fingerprint(robot):
    frames = robot.handshake()
    ids = [f for f in frames if isinstance(f, proto.Identity)]
    assert len(ids) == 1
    assert ids[0].robot_id == 3
    assert ids[0].fingerprint == proto.FINGERPRINT
    assert ids[0].accepted == 1


def test_robots_in_one_process_are_independent(sil_lib):
    a, b = SilRobot(sil_lib, 1), SilRobot(sil_lib, 2)
    try:
        a.handshake()
        a.send(proto.Setpoint(left=4.0, right=4.0))
        a.advance(50_000)
        b.send(proto.Setpoint(left=4.0, right=4.0))  # b never shook hands
        b.advance(50_000)
        assert a.outputs()[0] > 0
        assert b.outputs() == (0.0, 0.0)
    finally:
        a.close()
        b.close()


def test_advance_counts_control_ticks(robot):
    assert robot.advance(1_000_000) == 100  # 100 Hz


def test_reset_needs_a_new_handshake(robot, sil_lib):
    robot.handshake()
    robot.send(proto.Setpoint(left=3.0, right=3.0))
    robot.advance(30_000)
    assert robot.outputs()[0] > 0
    sil_lib.mt_sil_reset(robot.h)
    robot.t_us = 0
    robot.read_frames()
    robot.send(proto.Setpoint(left=3.0, right=3.0))
    robot.advance(30_000)
    assert robot.outputs() == (0.0, 0.0)


def _wheel_edges(angles, speeds, t0, t1):
    """Encoder edges of two wheels turning at constant `speeds` (rad/s) from t0 to t1
    (us), as (t_us, wheel, ab) tuples; `angles` (wheel radians) carry each wheel's position
    from call to call."""
    encoder = load_robot().encoder
    start = angles.copy()
    angles += np.asarray(speeds) * ((t1 - t0) * 1e-6)
    # the simulator's encoder works on motor-shaft angles; at constant speed one sample
    # interval over the whole step interpolates the edge times exactly
    edges, _ = edges_between(np.stack([start, angles]) * encoder.gear_ratio, t0, t1 - t0,
                             encoder.counts_per_motor_rev)
    return edges[["t_us", "wheel", "ab"]].tolist()


def test_closed_loop_reaches_the_setpoint_on_a_modelled_wheel(robot):
    """A first-order wheel (no-load speed 1/kff at full duty, 50 ms) driven by the SIL:
    the firmware's PID and speed estimate bring it to the commanded speed."""
    robot.handshake()
    kff = load_robot().pid.kff
    speed = [0.0, 0.0]
    angles = np.full(2, 0.5e-3)
    target = (6.0, -3.0)
    for k in range(150):  # 1.5 s in 10 ms steps, setpoints at 50 Hz
        if k % 2 == 0:
            robot.send(proto.Setpoint(left=target[0], right=target[1]), seq=k % 256)
        duty = robot.outputs()
        for i in range(2):
            speed[i] += 0.010 / 0.05 * (duty[i] / kff - 0.5 * math.copysign(1, speed[i] or 1) - speed[i])
        t0 = robot.t_us
        robot.advance(10_000, _wheel_edges(angles, speed, t0, t0 + 10_000))
    assert speed[0] == pytest.approx(target[0], abs=0.15)
    assert speed[1] == pytest.approx(target[1], abs=0.15)
    tel = [f for f in robot.read_frames() if isinstance(f, proto.Telemetry)]
    assert tel and tel[-1].speed_left == pytest.approx(target[0], abs=0.2)
    assert tel[-1].status & proto.Status.MOTORS_ENABLED


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(chunks=st.lists(st.binary(min_size=0, max_size=300), max_size=8))
def test_garbage_on_the_uart_never_moves_a_motor(sil_lib, chunks):
    r = SilRobot(sil_lib)
    try:
        for chunk in chunks:
            r.write(chunk)
            r.advance(7_000)
            assert r.outputs() == (0.0, 0.0)
        for f in r.read_frames():  # it may answer (pong, config reply), never with motion
            if isinstance(f, proto.Telemetry):
                assert not f.status & proto.Status.MOTORS_ENABLED
    finally:
        r.close()


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(setpoints=st.lists(st.tuples(st.floats(-32, 32), st.floats(-32, 32)), min_size=1, max_size=20))
def test_duty_stays_within_limits_for_any_valid_setpoints(sil_lib, setpoints):
    r = SilRobot(sil_lib)
    try:
        r.handshake()
        for left, right in setpoints:
            r.send(proto.Setpoint(left=left, right=right))
            r.advance(20_000)
            dl, dr = r.outputs()
            assert -1.0 <= dl <= 1.0 and -1.0 <= dr <= 1.0
    finally:
        r.close()


def test_uart_write_reports_how_many_bytes_fit(robot):
    assert robot.write(b"\x01" * 1000) == 256
    robot.advance(1000)  # processed: room again
    assert robot.write(b"\x01" * 10) == 10


def _last_telemetry(robot):
    tel = [f for f in robot.read_frames() if isinstance(f, proto.Telemetry)]
    assert tel, "no telemetry"
    return tel[-1]


def test_edges_are_applied_up_to_the_target_time_only(robot):
    # one forward edge on each side of t_us = 10 ms, a reverse one on the right wheel,
    # and an edge for a wheel that does not exist
    robot.advance(10_000, [(4_000, 0, 0b01), (6_000, 1, 0b10), (7_000, 5, 0b01), (15_000, 0, 0b11)])
    robot.advance(100_000)
    t = _last_telemetry(robot)
    assert (t.enc_left, t.enc_right) == (1, -1)
    assert not t.status & (proto.Status.ENCODER_FAULT_LEFT | proto.Status.ENCODER_FAULT_RIGHT)


def test_illegal_transition_sets_the_encoder_fault_flag(robot):
    robot.advance(10_000, [(1_000, 0, 0b11)])  # 00 -> 11: both channels at once
    robot.advance(100_000)
    t = _last_telemetry(robot)
    assert t.status & proto.Status.ENCODER_FAULT_LEFT
    assert not t.status & proto.Status.ENCODER_FAULT_RIGHT
    assert t.enc_left == 0


def test_telemetry_counts_rejected_frames(robot):
    frame = bytearray(proto.encode(proto.Ping(token=1)))
    frame[-3] ^= 0x55  # corrupt the CRC, keep the COBS structure
    robot.write(bytes(frame) + b"\x07\x07\x00")
    robot.advance(100_000)
    t = _last_telemetry(robot)
    assert t.rx_bad_crc + t.rx_bad_cobs + t.rx_bad_length >= 2
