"""The host's half of authenticated frames (protocol/README.md, "Authenticated frames";
the robot's half is firmware/core/frame_auth.h): the session key and the MAC of every
setpoint and config, with the siphash24 package's SipHash-2-4."""
from __future__ import annotations

import struct

import siphash24

from mitotiani import protocol

KEY_SIZE = 16
# The key of a robot nobody gave one: mt_sil_create's and the AVR image's .eeprom default.
TEST_KEY = bytes(range(KEY_SIZE))
_COUNTER_ID = struct.Struct("<IB")


_siphash = siphash24.siphash24


def _sip(key: bytes, data: bytes) -> bytes:
    return _siphash(data, key=key).digest()


def session_key(key: bytes, fingerprint: int, robot_id: int, session: int) -> bytes:
    """SipHash-2-4(K, ctx || 0) || SipHash-2-4(K, ctx || 1), ctx = fingerprint, robot id, nonce."""
    if len(key) != KEY_SIZE:
        raise ValueError(f"a robot key is {KEY_SIZE} bytes, got {len(key)}")
    ctx = struct.pack("<IBI", fingerprint, robot_id, session)
    return _sip(key, ctx + b"\0") + _sip(key, ctx + b"\1")


def tag(skey: bytes, counter: int, msg_id: int, payload) -> int:
    """The 32-bit MAC of one frame: SipHash-2-4 over counter u32, id u8, payload without mac
    (bytes-like)."""
    # intdigest: the digest's little-endian integer; its low 32 bits are its first 4 bytes
    return _siphash(_COUNTER_ID.pack(counter, msg_id) + payload, key=skey).intdigest() & 0xFFFFFFFF


class FrameSigner:
    """Signs the authenticated messages of one session. The replay counter mirrors the
    robot's: the next value above the last one used whose low byte is the frame's seq."""

    def __init__(self, key: bytes, fingerprint: int, robot_id: int, session: int):
        self._skey = session_key(key, fingerprint, robot_id, session)
        self.session = session
        self.counter = 0

    def encode(self, msg, seq: int) -> bytes:
        """The wire frame of msg signed for this seq (unsigned when unauthenticated)."""
        if not msg.AUTHENTICATED:
            return protocol.encode(msg, seq)
        return protocol.encode_signed(msg, seq, self.mac)

    def sign(self, msg, seq: int):
        """msg with its mac field set for a frame with this seq (msg itself when unauthenticated)."""
        if not msg.AUTHENTICATED:
            return msg
        return msg._replace(mac=protocol.decode_frame(self.encode(msg, seq)[:-1]).msg.mac)

    def mac(self, msg_id: int, seq: int, payload: bytes) -> int:
        """The MAC of the next frame of this id and seq, its payload given without the mac."""
        counter = (self.counter & ~0xFF) | seq
        if counter <= self.counter:
            counter += 0x100
        self.counter = counter
        return tag(self._skey, counter, msg_id, payload)
