"""Fleet: connect all (refusing a run on any failure), one (n, 2) call per step, stats table."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from link_support import FAST, breathe, poll_until
from mitotiani import protocol
from fake_robot_peer import telemetry
from mitotiani.links import FleetError, LinkManager, LinkState, RobotEntry, RobotLink
from mitotiani.links.link_status import LinkStatus
from mitotiani.links.table import format_status_table
from mitotiani.robot import load_robot

DESC = load_robot()


def fleet_of(peer_list, clock) -> LinkManager:
    # no marker ids: the scripted robots' ids are not bound to names here
    entries = [RobotEntry(f"r{i}", p.url, None, DESC) for i, p in enumerate(peer_list)]
    return LinkManager(entries, clock=clock, settings=FAST)


def test_one_wrong_firmware_refuses_the_run_and_names_only_that_robot(peers, clock):
    good1, bad, good2 = peers(), peers(fingerprint=protocol.FINGERPRINT + 1), peers()
    fleet = fleet_of([good1, bad, good2], clock)
    with pytest.raises(FleetError) as info:
        fleet.connect_all(step=breathe)
    assert set(info.value.failures) == {"r1"}
    assert info.value.fingerprint_mismatch
    assert "r1" in str(info.value) and f"0x{protocol.FINGERPRINT + 1:08X}" in str(info.value)
    assert [l.state for l in fleet.links] == [LinkState.READY, LinkState.FAILED, LinkState.READY]
    fleet.close()


def test_connect_reports_every_missing_port(clock):
    fleet = LinkManager([RobotEntry("x", "/dev/rfcomm-nope-1", 0, DESC),
                         RobotEntry("y", "/dev/rfcomm-nope-2", 1, DESC)], clock=clock, settings=FAST)
    with pytest.raises(FleetError) as info:
        fleet.connect_all(step=breathe)
    assert set(info.value.failures) == {"x", "y"}
    assert "/dev/rfcomm-nope-1" in str(info.value) and "/dev/rfcomm-nope-2" in str(info.value)
    assert not info.value.fingerprint_mismatch


wheel_rows = arrays(float, (3, 2), elements=st.floats(-32.0, 32.0, allow_nan=False))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(wheels=wheel_rows)
def test_each_robot_receives_its_own_row(peers, clock, wheels):
    peer_list = [peers(), peers(), peers()]
    fleet = fleet_of(peer_list, clock)
    fleet.connect_all(step=breathe)
    seqs = fleet.send_wheel_speeds(wheels)
    assert (seqs >= 0).all()
    assert poll_until(fleet, lambda: all(len(p.setpoints) == 1 for p in peer_list))
    got = np.array([p.setpoints[0][1:] for p in peer_list])
    np.testing.assert_allclose(got, wheels, atol=0.0005 + 1e-12)  # 1 mrad/s fixed point
    assert [p.setpoints[0][0] for p in peer_list] == seqs.tolist()
    fleet.close()
    for p in peer_list:
        p.stop()


def test_bad_wheel_arrays_are_refused_naming_the_robot(peers, clock):
    fleet = fleet_of([peers(), peers()], clock)
    fleet.connect_all(step=breathe)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        fleet.send_wheel_speeds(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="r1"):
        fleet.send_wheel_speeds(np.array([[0.0, 0.0], [np.nan, 1.0]]))
    with pytest.raises(ValueError, match=r"robot r1: setpoint.right = 99.0.*nothing was sent"):
        fleet.send_wheel_speeds(np.array([[0.0, 0.0], [0.0, 99.0]]))
    assert [l.counters.setpoints_sent for l in fleet.links] == [0, 0]
    fleet.close()


def test_configure_all_reports_a_robot_that_is_not_ready(peers, clock):
    good, bad = peers(), peers(fingerprint=protocol.FINGERPRINT ^ 1)
    fleet = fleet_of([good, bad], clock)
    with pytest.raises(FleetError):
        fleet.connect_all(step=breathe)
    with pytest.raises(FleetError) as info:
        fleet.configure_all(step=breathe)
    assert set(info.value.failures) == {"r1"} and "failed" in str(info.value.failures["r1"])
    assert fleet["r0"].config_outcome.accepted
    fleet.close()


def test_configure_all_names_robot_and_field(peers, clock):
    fleet = fleet_of([peers(), peers(config_reject_field="kp")], clock)
    fleet.connect_all(step=breathe)
    with pytest.raises(FleetError) as info:
        fleet.configure_all(step=breathe)
    assert set(info.value.failures) == {"r1"}
    assert "'kp'" in str(info.value.failures["r1"])
    fleet.close()


def test_stats_table_has_a_row_per_robot_with_identity_and_counters(peers, clock):
    fleet = fleet_of([peers(robot_id=11), peers(robot_id=12)], clock)
    fleet.connect_all(step=breathe)
    for _ in range(5):
        clock.advance(0.02)
        fleet.send_wheel_speeds(np.ones((2, 2)))
    assert poll_until(fleet, lambda: all(l.counters.telemetry_received == 5 for l in fleet.links))
    table = fleet.stats_table().splitlines()
    assert len(table) == 3
    for line, rid in zip(table[1:], (11, 12)):
        assert f" {rid} " in line and "ready" in line and "ok" in line
        assert "handshake_done,motors_enabled" in line and "7.40 V" in line
    statuses = fleet.status()
    assert [s.counters.setpoints_sent for s in statuses] == [5, 5]
    assert all(s.fingerprint_ok for s in statuses)
    fleet.close()


def test_status_shows_the_robots_own_receive_rejects_by_reason(clock):
    link = RobotLink("loop://", "r", clock=clock)
    link.open()
    link.poll()
    link.port.write(protocol.encode(protocol.Identity(robot_id=1, fw_major=1, fw_minor=0, fw_patch=0,
                                                      protocol_version=protocol.PROTOCOL_VERSION,
                                                      fingerprint=protocol.FINGERPRINT, accepted=1, session=1)))
    status = int(protocol.Status.HANDSHAKE_DONE | protocol.Status.ENCODER_FAULT_LEFT)
    link.port.write(protocol.encode(telemetry(10, 0, status, rx_bad_crc=4, rx_unknown_id=2, loop_overruns=9), seq=1))
    link.poll()
    s = LinkStatus.of(link)
    assert s.robot_rejected == {"bad_cobs": 0, "bad_length": 0, "bad_crc": 4, "unknown_id": 2, "bad_version": 0}
    assert s.status_flags == ("handshake_done", "encoder_fault_left")
    row = format_status_table([s]).splitlines()[1]
    assert "bad_crc=4,unknown_id=2" in row and " 9 " in row
    link.close()


def _in_range(w: np.ndarray) -> bool:
    """The schema's range check as numpy spells it (NaN fails both comparisons)."""
    lo = np.array([f.min for f in protocol.Setpoint.FIELDS[:2]])
    hi = np.array([f.max for f in protocol.Setpoint.FIELDS[:2]])
    return bool(((w >= lo) & (w <= hi)).all())


any_wheels = st.integers(1, 5).flatmap(lambda n: arrays(float, (n, 2), elements=st.one_of(
    st.floats(-40.0, 40.0), st.sampled_from([-32.0, 32.0, np.nextafter(32.0, 33.0),
                                             np.nextafter(-32.0, -33.0), -0.0]),
    st.floats(allow_nan=True, allow_infinity=True))))


@settings(max_examples=200, deadline=None)
@given(wheels=any_wheels)
def test_a_row_out_of_range_refuses_the_whole_call_before_anything_moves(wheels):
    # Links never opened: a row in range reaches each link (not ready: not sent, counted);
    # a refused call reaches none.
    fleet = LinkManager([RobotEntry(f"r{i}", f"/dev/nope{i}", None, DESC)
                         for i in range(len(wheels))], settings=FAST)
    if _in_range(wheels):
        assert fleet.send_wheel_speeds(wheels).tolist() == [-1] * len(wheels)
        assert [l.counters.setpoints_not_ready for l in fleet.links] == [1] * len(wheels)
    else:
        with pytest.raises(ValueError, match="robot"):
            fleet.send_wheel_speeds(wheels)
        assert [l.counters.setpoints_not_ready for l in fleet.links] == [0] * len(wheels)
