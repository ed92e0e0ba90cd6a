"""The compiled setpoint frame (links/setpoint_kernel.py) is, byte for byte, the one the
Python encoder signs (protocol.encode_signed with FrameSigner.mac): any wheel speeds in
range, seq, replay counter, key and session; its SipHash-2-4 is the siphash24 package's."""
from __future__ import annotations

import numpy as np
import siphash24
from hypothesis import given, settings, strategies as st

from mitotiani import protocol
from mitotiani.links import setpoint_kernel as kernel
from mitotiani.links.frame_auth import FrameSigner

assert kernel.LAYOUT is not None, "the schema's setpoint is the one the kernel encodes"
VERSION_BYTE, MSG_ID, INV, LO, HI = kernel.LAYOUT
speeds = st.one_of(st.floats(LO, HI), st.sampled_from([LO, HI, 0.0, -0.0, 0.0005, -0.0005,
                                                       0.0015, -0.0025, 5e-324, 31.9995]))


@settings(max_examples=500, deadline=None)
@given(left=speeds, right=speeds, seq=st.integers(0, 255), counter=st.integers(0, 2 ** 32 - 300),
       key=st.binary(min_size=16, max_size=16), robot=st.integers(0, 255),
       session=st.integers(0, 2 ** 32 - 1))
def test_the_compiled_frame_is_the_python_one(left, right, seq, counter, key, robot, session):
    python, compiled = (FrameSigner(key, protocol.FINGERPRINT, robot, session) for _ in range(2))
    python.counter = compiled.counter = counter
    expected = protocol.encode_signed(protocol.Setpoint(left, right), seq, python.mac)
    out = np.empty(kernel.MAX_FRAME, np.uint8)
    n = kernel.encode(left, right, seq, compiled.next_counter(seq), compiled.k0, compiled.k1,
                      VERSION_BYTE, MSG_ID, INV, out)
    assert out[:n].tobytes() == expected
    assert compiled.counter == python.counter


@settings(max_examples=300, deadline=None)
@given(key=st.binary(min_size=16, max_size=16), data=st.binary(max_size=40))
def test_siphash_is_the_packages(key, data):
    k0, k1 = int.from_bytes(key[:8], "little"), int.from_bytes(key[8:], "little")
    got = kernel.siphash24(np.uint64(k0), np.uint64(k1), np.frombuffer(data, np.uint8), len(data))
    # intdigest: the digest as a signed 64-bit integer
    assert int(got) == siphash24.siphash24(data, key=key).intdigest() % 2 ** 64
