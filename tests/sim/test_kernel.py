"""The compiled plant period agrees with the numpy reference implementation."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani_sim.plant import Plant, Slip, kernel

pytestmark = pytest.mark.skipif(kernel.period is None, reason="numba not installed")

duty_seqs = st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=6)


@settings(max_examples=25, deadline=None)
@given(duties=duty_seqs, hold=st.integers(1, 40), dt_us=st.sampled_from([10_000, 3_333, 6_667]),
       th=st.floats(-3, 3))
def test_compiled_period_matches_numpy(robot, duties, hold, dt_us, th):
    poses = np.array([[0.1, -0.2, th], [0.0, 0.3, -th]])
    fast = Plant(robot, poses, use_kernel=True)
    ref = Plant(robot, poses, use_kernel=False)
    t = 0
    for left, right in duties:               # steps, reversals, stops, breakaways
        duty = np.array([[left, right], [right, 0.0]])
        for _ in range(hold):
            e_fast, r_fast = fast.step(duty, t, dt_us)
            e_ref, r_ref = ref.step(duty, t, dt_us)
            assert len(e_fast) == len(e_ref)
            np.testing.assert_array_equal(r_fast, r_ref)
            for field in ("wheel", "ab"):
                np.testing.assert_array_equal(np.sort(e_fast[field]), np.sort(e_ref[field]))
            np.testing.assert_allclose(e_fast["t_us"].astype(float), e_ref["t_us"].astype(float), atol=1)
            t += dt_us
    np.testing.assert_allclose(fast.drive.x, ref.drive.x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast.pose, ref.pose, atol=1e-10)
    mid = t - dt_us // 2
    for a, b in zip(fast.state_at(mid), ref.state_at(mid)):
        np.testing.assert_allclose(a, b, atol=1e-9)


def test_compiled_period_with_slip_noise_matches_numpy(robot):
    out = []
    for use in (True, False):
        plant = Plant(robot, np.zeros((3, 3)), slip=Slip(0.9, 0.05), use_kernel=use,
                      rng=np.random.default_rng(4))
        for k in range(80):
            plant.step(np.array([[0.5, 0.7], [0.6, 0.6], [-0.4, 0.3]]), k * 10_000, 10_000)
        out.append(plant.pose)
    np.testing.assert_allclose(out[0], out[1], atol=1e-10)
