"""The link's one-pass signed frames (FrameSigner.encode, protocol.encode_signed) against
the specification written out step by step: encode the message, take the payload before
the mac out of the decoded frame, MAC it under the replay counter, set the mac, encode
again. Same bytes for any setpoint, config and seq sequence, replay counter included."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani import protocol
from mitotiani.links.frame_auth import TEST_KEY, FrameSigner, tag

from protocol_support import messages_of

SIGNED = [m for m in protocol.MESSAGES if m.AUTHENTICATED]


class ReferenceSigner:
    """protocol/README.md "Authenticated frames", spelled out with no shortcut."""

    def __init__(self, signer: FrameSigner):
        self.skey, self.counter = signer._skey, 0

    def encode(self, msg, seq: int) -> bytes:
        if not msg.AUTHENTICATED:
            return protocol.encode(msg, seq)
        body = protocol.cobs_decode(protocol.encode(msg, seq)[:-1])       # header, payload, CRC
        payload = body[protocol.HEADER_SIZE:-protocol.CRC_SIZE - 4]       # without the mac
        counter = (self.counter & ~0xFF) | seq
        if counter <= self.counter:
            counter += 0x100
        self.counter = counter
        return protocol.encode(msg._replace(mac=tag(self.skey, counter, msg.MSG_ID, payload)), seq)


frames = st.lists(st.tuples(st.one_of([messages_of(m) for m in protocol.MESSAGES]),
                            st.integers(0, 255)), min_size=1, max_size=12)


@settings(max_examples=150, deadline=None)
@given(frames, st.integers(0, 2**32 - 1), st.integers(0, 255))
def test_one_pass_signing_gives_the_reference_bytes(sequence, session, robot_id):
    signer = FrameSigner(TEST_KEY, protocol.FINGERPRINT, robot_id, session)
    reference = ReferenceSigner(signer)
    for msg, seq in sequence:
        assert signer.encode(msg, seq) == reference.encode(msg, seq)
    assert signer.counter == reference.counter


@settings(max_examples=50, deadline=None)
@given(st.sampled_from(SIGNED).flatmap(messages_of), st.integers(0, 255))
def test_sign_sets_the_mac_that_encode_sends(msg, seq):
    a = FrameSigner(TEST_KEY, protocol.FINGERPRINT, 1, 7)
    b = FrameSigner(TEST_KEY, protocol.FINGERPRINT, 1, 7)
    assert protocol.encode(a.sign(msg, seq), seq) == b.encode(msg, seq)


def test_encode_signed_refuses_a_message_without_a_mac():
    with pytest.raises(protocol.EncodeError, match="Stop has no mac"):
        protocol.encode_signed(protocol.Stop(), 0, lambda *_: 0)
