"""Handshake, open errors and config against a scripted robot on socket://."""
from __future__ import annotations

import dataclasses
import socket
import struct

import pytest

from fake_robot_peer import MemoryRobotPort, Script, ScriptedRobot
from link_support import FAST, THREADED, breathe, poll_until, wait_until
from mitotiani import protocol
from mitotiani.links import (ConfigRejected, ConfigTimeout, FingerprintMismatch, HandshakeRefused, HandshakeTimeout,
                             LinkState, PortOpenError, RobotLink)
from mitotiani.links.config_message import config_from_robot
from mitotiani.robot import load_robot

# Config retries against the in-memory robot: its answers are there at once, so the count
# of tries is exact; no telemetry flows without setpoints, so silence is out of the way.
CONFIG_RETRY = dataclasses.replace(FAST, config_timeout_s=0.05, config_tries=5, silence_timeout_s=1e6)


def memory_link(name: str, clock, **script):
    robot = ScriptedRobot(Script(**script))
    port = MemoryRobotPort(robot)
    link = RobotLink("mem://robot", name, clock=clock, settings=CONFIG_RETRY, opener=port.opener)
    link.connect(step=lambda: clock.advance(0.01))
    return link, robot


def test_handshake_reaches_ready_with_the_robots_identity(peers, clock):
    peer = peers(robot_id=42)
    link = RobotLink(peer.url, "r42", clock=clock, settings=FAST)
    link.open()
    assert poll_until(link, lambda: link.state == LinkState.READY)
    assert link.identity.robot_id == 42
    assert (link.identity.fw_major, link.identity.fw_minor, link.identity.fw_patch) == (1, 2, 3)
    assert link.robot_fingerprint == protocol.FINGERPRINT
    link.close()
    assert link.state == LinkState.CLOSED


def test_fingerprint_mismatch_names_both_fingerprints_and_says_reflash(peers, clock):
    other = protocol.FINGERPRINT ^ 0x5A5A0001
    peer = peers(fingerprint=other)
    link = RobotLink(peer.url, "old", clock=clock, settings=FAST)
    with pytest.raises(FingerprintMismatch) as info:
        link.connect(step=breathe, timeout_s=1e9)  # clock frozen: waits for the answer only
    text = str(info.value)
    assert f"0x{other:08X}" in text and f"0x{protocol.FINGERPRINT:08X}" in text
    assert "mitotiani flash" in text
    assert info.value.robot_fingerprint == other
    assert link.state == LinkState.FAILED
    link.close()


def test_identity_claiming_another_protocol_version_is_refused_naming_both(peers, clock):
    # the fingerprint matches, but the firmware says it was built for another protocol version
    peer = peers(protocol_version=protocol.PROTOCOL_VERSION + 1)
    link = RobotLink(peer.url, "odd", clock=clock, settings=FAST)
    with pytest.raises(FingerprintMismatch) as info:
        link.connect(step=breathe, timeout_s=1e9)
    text = str(info.value)
    assert f"v{protocol.PROTOCOL_VERSION + 1} " in text and f"v{protocol.PROTOCOL_VERSION} " in text
    assert link.state == LinkState.FAILED
    assert peer.setpoints == []  # nothing moved
    link.close()


def test_a_robot_that_refuses_the_session_is_reported_not_retried(peers, clock):
    peer = peers(accepted=0)
    changes = []
    link = RobotLink(peer.url, "shy", clock=clock, settings=FAST, on_state=changes.append)
    with pytest.raises(HandshakeRefused, match="accepted = 0"):
        link.connect(step=breathe)
    assert [c.new for c in changes] == [LinkState.CONNECTING, LinkState.HANDSHAKING, LinkState.FAILED]
    assert changes[-1].error is link.last_error
    assert peer.hellos == 1


def test_silent_robot_times_out_after_the_configured_tries_on_the_injected_clock(peers, clock):
    peer = peers(answer_hello=False)
    link = RobotLink(peer.url, "mute", clock=clock, settings=FAST)
    with pytest.raises(HandshakeTimeout) as info:
        link.connect(step=lambda: clock.advance(0.05))
    assert peer.url in str(info.value) and "mitotiani flash" in str(info.value)
    assert wait_until(lambda: peer.hellos == FAST.handshake_tries)
    assert link.state == LinkState.FAILED


def test_missing_device_names_the_port_and_rfcomm_bind(clock):
    link = RobotLink("/dev/rfcomm-does-not-exist", clock=clock)
    with pytest.raises(PortOpenError) as info:
        link.connect(step=breathe)
    assert "no such port /dev/rfcomm-does-not-exist" in str(info.value)
    assert "rfcomm bind" in str(info.value)


def test_refused_socket_names_the_url(clock):
    with socket.socket() as s:  # a port that nobody listens on
        s.bind(("127.0.0.1", 0))
        url = f"socket://127.0.0.1:{s.getsockname()[1]}"
    link = RobotLink(url, clock=clock)
    with pytest.raises(PortOpenError) as info:
        link.connect(step=breathe)
    assert url in str(info.value) and "listening" in str(info.value)


def test_config_accepted_is_sent_once_with_the_description_values(peers, clock):
    peer = peers()
    link = RobotLink(peer.url, clock=clock, settings=FAST)
    link.connect(step=breathe)
    cfg = config_from_robot()
    link.configure(cfg, step=breathe)
    assert link.config_outcome.accepted
    assert len(peer.configs) == 1
    assert peer.configs[0].watchdog_ms == cfg.watchdog_ms
    link.close()


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(protocol.Config)])
def test_config_reject_names_the_schema_field(peers, clock, field):
    peer = peers(config_reject_field=field, config_reject_result="inconsistent")
    link = RobotLink(peer.url, clock=clock, settings=FAST)
    link.connect(step=breathe)
    with pytest.raises(ConfigRejected) as info:
        link.configure(config_from_robot(), step=breathe)
    assert info.value.field == field
    assert f"'{field}'" in str(info.value) and "inconsistent" in str(info.value)
    link.close()


def test_out_of_range_setpoint_is_refused_before_it_reaches_the_wire(peers, clock):
    peer = peers()
    link = RobotLink(peer.url, clock=clock, settings=FAST)
    link.connect(step=breathe)
    with pytest.raises(ValueError, match="left"):
        link.send_setpoint(1e3, 0.0)
    assert link.counters.setpoints_sent == 0
    link.close()


def test_garbage_from_a_threaded_robot_is_counted_and_telemetry_keeps_flowing(peers):
    peer = peers(telemetry_hz=100)
    link = RobotLink(peer.url, settings=THREADED)
    link.connect(threaded=True)
    try:
        for burst in (b"\x13\x37" * 30 + b"\x00", b"\x00\x00\xff\x01\x00", bytes(range(1, 200)) + b"\x00"):
            seen = link.counters.telemetry_received
            peer.send_raw(burst)
            assert wait_until(lambda: link.counters.telemetry_received > seen + 3)
        assert sum(link.counters.rejected.values()) >= 3
        assert link.state == LinkState.READY and link.counters.drops == 0
    finally:
        link.close()


def test_an_unknown_config_verdict_is_a_rejection_naming_the_field(clock):
    link = RobotLink("loop://", clock=clock)
    link.open()
    link.poll()
    link.port.write(protocol.encode(protocol.Identity(robot_id=1, fw_major=1, fw_minor=0, fw_patch=0,
                                                      protocol_version=protocol.PROTOCOL_VERSION,
                                                      fingerprint=protocol.FINGERPRINT, accepted=1, session=1)))
    link.poll()
    link.request_config(config_from_robot())
    # The encoder refuses verdicts the schema does not know: build the frame by hand.
    body = bytes([protocol.PROTOCOL_VERSION << 4, protocol.ConfigReply.MSG_ID, 0, 200, 1])
    link.port.write(protocol.cobs_encode(body + struct.pack("<H", protocol.crc16(body))) + b"\x00")
    link.poll()
    outcome = link.config_outcome
    assert not outcome.accepted and outcome.field == "ki" and "unknown verdict" in outcome.result
    link.close()


def test_unanswered_config_is_retried_then_refused_naming_the_robot_and_the_tries(clock):
    link, robot = memory_link("deaf", clock, answer_config=False)
    with pytest.raises(ConfigTimeout) as info:
        link.configure(config_from_robot(load_robot()), step=lambda: clock.advance(0.01))
    text = str(info.value)
    assert "deaf" in text and "mem://robot" in text and f"{CONFIG_RETRY.config_tries} tries" in text
    assert len(robot.configs) == CONFIG_RETRY.config_tries
    link.close()


def test_a_lost_config_reply_is_retried_until_one_arrives(clock):
    link, robot = memory_link("late", clock, answer_config=False)
    link.request_config(config_from_robot(load_robot()))
    assert len(robot.configs) == 1
    robot.script.answer_config = True      # the first reply was lost; the next try gets one
    assert link.wait_for(lambda: link.config_outcome is not None, 1e9, lambda: clock.advance(0.01))
    assert link.config_outcome.accepted and len(robot.configs) == 2
    link.close()
