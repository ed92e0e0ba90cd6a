"""Frames written into loop:// come back through the link's decoder (lockstep mode)."""
from __future__ import annotations

import struct

from hypothesis import HealthCheck, assume, given, settings, strategies as st

from mitotiani import protocol
from mitotiani.links import LinkState, RobotLink
from fake_robot_peer import telemetry

READY_STATUS = int(protocol.Status.HANDSHAKE_DONE | protocol.Status.MOTORS_ENABLED)


def roundtrip(msg):
    """What the link should see: the message after fixed-point encoding."""
    return protocol.decode_frame(protocol.encode(msg)[:-1]).msg


def ready_loop_link(clock) -> RobotLink:
    link = RobotLink("loop://", "looped", clock=clock)
    link.open()
    link.poll()
    assert link.state == LinkState.HANDSHAKING
    link.port.write(protocol.encode(protocol.Identity(
        robot_id=7, fw_major=1, fw_minor=0, fw_patch=0, protocol_version=protocol.PROTOCOL_VERSION,
        fingerprint=protocol.FINGERPRINT, accepted=1, session=1), seq=0))
    link.poll()
    assert link.state == LinkState.READY
    return link


def test_own_hello_echoed_by_loop_is_counted_as_unexpected_and_identity_makes_it_ready(clock):
    link = ready_loop_link(clock)
    assert link.identity.robot_id == 7
    assert link.counters.unexpected_messages >= 1  # our own hello came back
    link.close()


def test_telemetry_written_into_loop_is_decoded_and_kept_as_latest(clock):
    link = ready_loop_link(clock)
    first = telemetry(5000, 0, READY_STATUS, speed_left=1.25, duty_right=-0.5)
    second = telemetry(5050, 0, READY_STATUS, enc_left=-123456, battery_mv=7012)
    link.port.write(protocol.encode(first, seq=1) + protocol.encode(second, seq=2))
    link.poll()
    assert link.telemetry == roundtrip(second)
    assert link.counters.telemetry_received == 2
    assert link.counters.rx_frames_missing == 0
    link.close()


def raw_frame(header: bytes, payload: bytes, crc_fix: int = 0) -> bytes:
    body = header + payload
    crc = (protocol.crc16(body) ^ crc_fix) & 0xFFFF
    return protocol.cobs_encode(body + struct.pack("<H", crc)) + b"\x00"


def test_bad_frames_are_counted_by_reason_and_the_link_stays_ready(clock):
    link = ready_loop_link(clock)
    good = protocol.encode(protocol.Pong(token=1, uptime_ms=2), seq=1)
    version = protocol.PROTOCOL_VERSION << 4
    payload = good_payload = protocol.cobs_decode(good[:-1])[3:-2]
    link.port.write(raw_frame(bytes([version, protocol.Pong.MSG_ID, 1]), good_payload, crc_fix=0x0101))
    link.port.write(raw_frame(bytes([version, 250, 1]), payload))
    link.port.write(raw_frame(bytes([((protocol.PROTOCOL_VERSION + 1) % 16) << 4, protocol.Pong.MSG_ID, 1]), payload))
    link.port.write(raw_frame(bytes([version, protocol.Pong.MSG_ID, 1]), payload[:-1]))
    link.port.write(bytes([0x05, 0x01, 0x00]))  # COBS code promises 4 more bytes, delimiter after 1
    link.poll()
    rejected = link.counters.rejected
    assert rejected["bad_crc"] == 1
    assert rejected["unknown_id"] == 1
    assert rejected["bad_version"] == 1
    assert rejected["bad_length"] == 1
    assert rejected["bad_cobs"] == 1
    assert link.state == LinkState.READY
    link.close()


garbage = st.binary(min_size=1, max_size=48)


def undecodable(chunk: bytes) -> bool:
    for piece in chunk.split(b"\x00"):
        if piece:
            try:
                protocol.decode_frame(piece)
                return False
            except protocol.FrameError:
                pass
    return True


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(chunks=st.lists(st.tuples(garbage, st.booleans()), min_size=1, max_size=12),
       split_at=st.integers(min_value=1, max_value=64))
def test_garbage_between_frames_never_costs_a_valid_frame(clock, chunks, split_at):
    for chunk, _ in chunks:
        assume(undecodable(chunk))
    link = ready_loop_link(clock)
    stream, frames, pieces = b"", 0, 0
    for i, (chunk, frame_follows) in enumerate(chunks):
        stream += chunk + b"\x00"        # the robot resynchronises at the next delimiter
        pieces += sum(1 for p in chunk.split(b"\x00") if p)
        if frame_follows:
            frames += 1
            stream += protocol.encode(telemetry(1000 + i, 0, READY_STATUS), seq=(1 + i) % 256)
    # Arrive in arbitrary pieces, as a radio delivers them.
    for k in range(0, len(stream), split_at):
        link.port.write(stream[k:k + split_at])
        link.poll()
    assert link.counters.telemetry_received == frames
    assert sum(link.counters.rejected.values()) == pieces
    assert link.state == LinkState.READY
    link.close()
