"""The world with the real firmware (SIL library) driven through the real protocol over
sim:// ports: wheel speed steps, telemetry against the plant, the link watchdog, repeatability."""
import numpy as np
import pytest
import serial

from mitotiani import protocol as P
from mitotiani_sim.link import LinkConfig
from mitotiani_sim.world import World

from .helpers import LockstepHost, SetpointSigner


@pytest.fixture
def world(robot):
    with World([[0.0, 0.0, 0.0]], robot=robot, names=["solo"], seed=1) as w:
        yield w


def test_wheel_speed_step_settles_on_the_setpoint(world, robot):
    host = LockstepHost(world)
    host.hello()
    host.run(0.5)
    assert host.identity is not None and host.identity.accepted == 1
    assert np.all(host.speeds_between(0, 0.5) == 0)          # no motion before a setpoint
    target = np.array([12.0, -7.0])
    host.run(3.0, setpoint=target)
    start = 0.5
    # Stated bound: within 2 % of the step from 0.6 s after it to the end (accel limit
    # 120 rad/s^2 takes 0.1 s, PI loop ~0.3 s), and within 0.5 % on average at the end.
    settled = host.speeds_between(start + 0.6, start + 3.0)
    assert np.max(np.abs(settled - target)) < 0.02 * np.abs(target).max()
    assert np.allclose(settled[-30:].mean(axis=0), target, rtol=0.005)
    early = host.speeds_between(start, start + 0.05)
    assert np.all(np.abs(early).max(axis=0) < 0.5 * np.abs(target))   # it is a step, not a jump


def test_telemetry_speeds_and_counts_agree_with_the_plant(world, robot):
    host = LockstepHost(world)
    host.hello()
    host.run(2.5, setpoint=(9.0, 4.0))
    t = np.array(host.trace_t)
    angle = np.array(host.trace_angle)
    late = [m for when, m in host.telemetry if when > 1.5]
    assert len(late) >= 15                                     # 20 Hz telemetry
    rad_per_count = robot.encoder.rad_per_count
    for m in late:
        sent_at = m.uptime_ms * 1e-3                           # firmware clock = world clock
        plant_angle = [np.interp(sent_at, t, angle[:, k]) for k in range(2)]
        for count, a in zip((m.enc_left, m.enc_right), plant_angle):
            assert abs(count * rad_per_count - a) <= 2 * rad_per_count
    speeds = np.array([[m.speed_left, m.speed_right] for m in late])
    plant = host.speeds_between(1.5, 2.5)
    np.testing.assert_allclose(speeds.mean(axis=0), plant.mean(axis=0), rtol=0.01)


def test_link_outage_stops_the_robot_within_the_watchdog_and_it_resumes(robot):
    down, up = 2.0, 4.0
    cfg = LinkConfig(outages=((down, up),))
    with World([[0, 0, 0]], robot=robot, link=cfg, names=["cut"]) as world:
        host = LockstepHost(world)
        host.hello()
        host.run(6.5, setpoint=(10.0, 10.0))
        watchdog = robot.link.watchdog_ms * 1e-3
        # The last setpoint before the outage arrives at most latency_max after `down`.
        stop_by = down + cfg.latency_max_s + watchdog
        assert np.all(host.speeds_between(down - 0.5, down) > 9.5)
        assert np.all(np.abs(host.duties_between(down, down + 0.2)) > 0.3)   # not stopped early
        # Motors off within the watchdog timeout (plus one control period) ...
        assert np.all(host.duties_between(stop_by + 0.01 + 1 / 30, up) == 0)
        # ... so the wheels brake to ~0 (mechanical time constant ~60 ms) within 0.3 s more.
        assert np.all(np.abs(host.speeds_between(stop_by + 0.3, up)) < 0.05)
        heard_while_down = [m for when, m in host.telemetry if down + 0.05 < when < up]
        assert heard_while_down == []
        after = [m for when, m in host.telemetry if when > up + 0.5]
        assert after and all(m.status & P.Status.MOTORS_ENABLED for m in after[-5:])
        assert np.all(np.abs(host.speeds_between(up + 1.0, 6.5) - 10.0) < 0.2)


def _drive_two(robot, seed, backend="sil", parallel=None):
    """Two robots streaming different setpoints over a lossy link for 2 s: their poses at
    every frame and the control ticks each firmware ran."""
    cfg = LinkConfig(drop_prob=0.02, corrupt_prob=0.01)
    with World([[0, 0, 0.3], [0.5, 0, 0]], robot=robot, link=cfg, seed=seed,
               names=["a", "b"], backend=backend, parallel=parallel) as world:
        hosts = [LockstepHost(world, i) for i in range(2)]
        for h in hosts:
            h.hello()
        path = []
        for _ in range(60):
            for h, sp in zip(hosts, [(8.0, 6.0), (5.0, 9.0)]):
                h.seq = (h.seq + 1) & 0xFF
                h.port.write(h.signing.setpoint(*sp, seq=h.seq))
                h.signing.read(h.port.read(4096))
            world.advance(1 / 30)
            path.append(world.poses())
        return np.array(path), [world.stats(i).ticks for i in range(2)]


@pytest.mark.parametrize("backend", ["sil", "pil"])
def test_same_seed_same_trajectory_other_seed_differs(robot, backend):
    (a, _), (b, _), (c, _) = (_drive_two(robot, s, backend) for s in (5, 5, 6))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.abs(a[-1, :, :2]).max() > 0.05                   # they did drive


@pytest.mark.parametrize("backend", ["sil", "pil"])
def test_firmware_stepped_in_parallel_gives_the_serial_run(robot, backend):
    serial_path, serial_ticks = _drive_two(robot, 5, backend, parallel=False)
    parallel_path, parallel_ticks = _drive_two(robot, 5, backend, parallel=True)
    assert np.array_equal(serial_path, parallel_path)
    assert serial_ticks == parallel_ticks and min(serial_ticks) > 150
    assert np.abs(serial_path[-1, :, :2]).max() > 0.05


def test_parallel_stepping_is_on_by_default_only_where_it_pays(robot):
    import os
    with World([[0, 0, 0], [0.5, 0, 0]], robot=robot, backend="pil", names=["p0", "p1"]) as w:
        assert w.parallel == ((os.cpu_count() or 1) >= 2)
    with World([[0, 0, 0]], robot=robot, backend="pil", names=["p2"]) as w:
        assert not w.parallel                                  # one robot: nothing to overlap
    with World([[0, 0, 0], [0.5, 0, 0]], robot=robot, backend="sil", names=["s0", "s1"]) as w:
        assert not w.parallel                                  # raw C calls: threads only cost


def test_reset_robot_stops_it_until_a_new_handshake(world):
    host = LockstepHost(world)
    host.hello()
    host.run(1.5, setpoint=(8.0, 8.0))
    world.reset_robot(0)
    host.run(1.0, setpoint=(8.0, 8.0))
    assert np.all(np.abs(host.speeds_between(2.2, 2.5)) < 0.05)
    host.hello()
    host.run(1.5, setpoint=(8.0, 8.0))
    assert np.all(np.abs(host.speeds_between(3.6, 4.0) - 8.0) < 0.2)
    # The firmware's decoders restart at A = B = 0 and the plant's encoders agree with that.
    after = [(when, m) for when, m in host.telemetry if when > 2.6]
    faults = P.Status.ENCODER_FAULT_LEFT | P.Status.ENCODER_FAULT_RIGHT
    assert after and not any(m.status & faults for _, m in after)
    # Its clock restarted at the reset (1.5 s); the frame is seen after tick, link and frame delays.
    when, first = after[0]
    assert 1.5 <= when - first.uptime_ms * 1e-3 <= 1.5 + 0.1
    assert min(m.enc_left for _, m in after) >= 0


def test_unknown_sim_robot_is_refused_naming_the_known_ones(world):
    with pytest.raises(serial.SerialException, match="solo"):
        serial.serial_for_url("sim://nobody")


def test_bytes_beyond_the_mcu_receive_buffer_are_lost_and_counted(robot):
    fast = LinkConfig(baud=2_000_000, latency_min_s=0.0, latency_max_s=0.0)
    with World([[0, 0, 0]], robot=robot, link=fast, names=["flood"]) as world:
        host = LockstepHost(world)
        host.port.write(bytes([0x55]) * 5000 + b"\0")           # 25 ms of garbage, one frame
        host.run(0.2)
        stats = world.stats(0)
        assert stats.to_robot.delivered == 5001
        assert stats.rx_overflow_bytes > 0                       # 256-byte buffer, 10 ms periods
        # The frame's own 0x00 was lost with the overflow: a delimiter resynchronises, and
        # the firmware answers a hello again.
        host.port.write(b"\0")
        host.hello()
        host.run(0.3)
        assert host.identity is not None


def test_an_outage_on_one_robot_leaves_the_others_driving(robot):
    cut = LinkConfig(outages=((1.5, 3.0),))
    with World([[0, 0, 0], [0.4, 0, 0]], robot=robot, link=[cut, LinkConfig()],
               names=["cut1", "ok1"]) as world:
        ports = [serial.serial_for_url(world.port_url(i), timeout=0) for i in range(2)]
        for p in ports:
            p.write(P.encode(P.Hello(P.FINGERPRINT)))
        speeds = []
        signing = [SetpointSigner() for _ in ports]
        for k in range(90):                                    # 3 s of 30 Hz setpoints
            for p, s in zip(ports, signing):
                p.write(s.setpoint(8.0, 8.0, seq=k & 0xFF))
                s.read(p.read(4096))
            world.advance(1 / 30)
            speeds.append(world.wheel_speeds())
        late = np.array(speeds[75:])                           # t > 2.5 s: robot 0 stopped
        assert np.all(np.abs(late[:, 0]) < 0.05)
        assert np.all(np.abs(late[:, 1] - 8.0) < 0.2)
