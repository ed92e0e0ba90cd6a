"""Any quadrature walk the plant could produce reaches the emulated firmware's decoders
intact: random forward/backward steps on both wheels, edges at least 40 µs apart on a wheel
(one encoder ISR is ~20 µs), end with the net count in telemetry and no encoder fault."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani import protocol as P
from mitotiani_sim.pil.backend import PilBackend
from mitotiani_sim.plant import EDGE_DTYPE, GRAY

walk = st.lists(st.sampled_from([-1, 1]), min_size=0, max_size=120)
gaps = st.lists(st.integers(40, 3000), min_size=120, max_size=120)


@settings(max_examples=12, deadline=None)
@given(left=walk, right=walk, left_gaps=gaps, right_gaps=gaps, right_offset=st.integers(0, 500))
def test_random_walks_are_counted_exactly(left, right, left_gaps, right_gaps, right_offset):
    rows = []
    for wheel, steps, gap, t in ((0, left, left_gaps, 10_000), (1, right, right_gaps, 10_000 + right_offset)):
        pos = 0
        for step, dt in zip(steps, gap):
            t += dt
            pos += step
            rows.append((t, wheel, int(GRAY[pos % 4])))
    rows.sort()
    edges = np.zeros(len(rows), EDGE_DTYPE)
    if rows:
        edges["t_us"], edges["wheel"], edges["ab"] = zip(*rows)
    b = PilBackend(robot_id=1)
    try:
        b.advance(5_000, np.zeros(0, EDGE_DTYPE))
        b.uart_write(P.encode(P.Hello(P.FINGERPRINT)))
        end = (rows[-1][0] if rows else 10_000) + 1_000
        b.advance(end, edges)
        b.advance(end + 120_000, np.zeros(0, EDGE_DTYPE))      # telemetry after the walk
        tel = [f.msg for f in P.StreamDecoder().feed(b.uart_read()) if isinstance(f.msg, P.Telemetry)]
        last = tel[-1]
        assert (last.enc_left, last.enc_right) == (sum(left), sum(right))
        assert not last.status & (P.Status.ENCODER_FAULT_LEFT | P.Status.ENCODER_FAULT_RIGHT)
    finally:
        b.close()
