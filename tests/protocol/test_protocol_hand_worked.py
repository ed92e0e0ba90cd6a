"""One frame worked out by hand from DESIGN §5, independent of the generator's reference
encoder: if the generator and its vectors drifted together, this still catches it."""
from mitotiani import protocol


def crc16_ccitt_false_bitwise(data: bytes) -> int:
    """CRC-16/CCITT-FALSE written out bit by bit: poly 0x1021, init 0xFFFF, no reflection."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def test_bitwise_crc_has_the_catalogue_check_value():
    assert crc16_ccitt_false_bitwise(b"123456789") == 0x29B1


def test_setpoint_frame_worked_by_hand():
    # Header: version 1 in the high nibble, flags 0 -> 0x10; setpoint id 3; seq 5.
    # Payload: left = 1.0 rad/s at 0.001 rad/s per count = 1000 = 0x03E8 -> e8 03 (LE);
    #          right = -1.0 rad/s = -1000 = 0xFC18 (two's complement) -> 18 fc;
    #          mac = 0x04030201 (the link's MAC tag, a u32) -> 01 02 03 04.
    body = bytes([0x10, 0x03, 0x05, 0xE8, 0x03, 0x18, 0xFC, 0x01, 0x02, 0x03, 0x04])
    crc = crc16_ccitt_false_bitwise(body)
    framed = body + bytes([crc & 0xFF, crc >> 8])          # CRC little-endian
    assert 0 not in framed, "the hand-worked COBS below assumes a frame with no zero byte"
    # COBS of a block with no zero: one code byte = length + 1, then the bytes; then 0x00.
    expected = bytes([len(framed) + 1]) + framed + b"\x00"
    assert protocol.encode(protocol.Setpoint(left=1.0, right=-1.0, mac=0x04030201), seq=5) == expected
    assert len(expected) == 15                             # DESIGN §5: <= 16 bytes with a MAC
    frame = protocol.decode_frame(expected[:-1])
    assert frame.seq == 5 and frame.msg == protocol.Setpoint(left=1.0, right=-1.0, mac=0x04030201)


def test_stop_frame_with_zero_bytes_worked_by_hand():
    # Stop: no payload. Body 10 04 00 has a zero (seq 0), so COBS splits it:
    # [code 03] 10 04 | [code ..] crc_lo crc_hi (when they are non-zero) | 00.
    body = bytes([0x10, 0x04, 0x00])
    crc = crc16_ccitt_false_bitwise(body)
    lo, hi = crc & 0xFF, crc >> 8
    assert 0 not in (lo, hi)
    expected = bytes([0x03, 0x10, 0x04, 0x03, lo, hi, 0x00])
    assert protocol.encode(protocol.Stop(), seq=0) == expected
