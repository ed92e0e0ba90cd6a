"""The simulator's compiled plant agrees with the independent numpy oracle (plant_oracle.py)."""
import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from mitotiani_sim.fleet import MarkerPlacement, RobotBuild, WheelBuild
from mitotiani_sim.plant import Plant, Slip, edges_between

from .plant_oracle import OraclePlant, numpy_edges

duty_seqs = st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=6)


def assert_same_edges(got, ref):
    (e_got, r_got), (e_ref, r_ref) = got, ref
    assert len(e_got) == len(e_ref)
    np.testing.assert_array_equal(r_got, r_ref)
    for field in ("wheel", "ab"):
        np.testing.assert_array_equal(np.sort(e_got[field]), np.sort(e_ref[field]))
    np.testing.assert_allclose(e_got["t_us"].astype(float), e_ref["t_us"].astype(float), atol=1)


@settings(max_examples=25, deadline=None)
@given(duties=duty_seqs, hold=st.integers(1, 40), dt_us=st.sampled_from([10_000, 3_333, 6_667]),
       th=st.floats(-3, 3))
def test_compiled_period_matches_numpy(robot, duties, hold, dt_us, th):
    poses = np.array([[0.1, -0.2, th], [0.0, 0.3, -th]])
    fast = Plant(robot, poses)
    ref = OraclePlant(robot, poses)
    t = 0
    for left, right in duties:               # steps, reversals, stops, breakaways
        duty = np.array([[left, right], [right, 0.0]])
        for _ in range(hold):
            assert_same_edges(fast.step(duty, t, dt_us), ref.step(duty, t, dt_us))
            t += dt_us
    np.testing.assert_allclose(fast.x, ref.x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast.pose, ref.pose, atol=1e-10)
    mid = t - dt_us // 2
    for a, b in zip(fast.state_at(mid), ref.state_at(mid)):
        np.testing.assert_allclose(a, b, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(duties=duty_seqs, hold=st.integers(1, 30), dt_us=st.sampled_from([10_000, 3_333]),
       r_int=st.floats(0.0, 2.0), loads=arrays(np.float64, 4, elements=st.floats(-8e-4, 8e-4)))
def test_compiled_sag_and_loads_match_numpy(robot, duties, hold, dt_us, r_int, loads):
    """Packs that sag (robot 1's at half robot 0's resistance) and external shaft loads,
    which also move where a wheel breaks away or sticks."""
    poses = np.array([[0.1, -0.2, 0.3], [0.0, 0.3, -1.0]])
    wheel = WheelBuild(robot.geometry.wheel_radius_m, robot.motor)     # free tyres, as the oracle
    fast = Plant(robot, poses, builds=[RobotBuild(wheel, wheel, robot.geometry.wheel_base_m,
                                                  MarkerPlacement(), r) for r in (r_int, 0.5 * r_int)])
    ref = OraclePlant(robot, poses, internal_ohm=[r_int, 0.5 * r_int])
    fast.load[:] = ref.load[:] = loads
    t = 0
    for left, right in duties:
        duty = np.array([[left, right], [right, -left]])
        for _ in range(hold):
            assert_same_edges(fast.step(duty, t, dt_us), ref.step(duty, t, dt_us))
            t += dt_us
    np.testing.assert_allclose(fast.x, ref.x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast.pose, ref.pose, atol=1e-10)


def test_compiled_period_with_slip_noise_matches_numpy(robot):
    out = []
    for cls in (Plant, OraclePlant):
        plant = cls(robot, np.zeros((3, 3)), slip=Slip(0.9, 0.05), rng=np.random.default_rng(4))
        for k in range(80):
            plant.step(np.array([[0.5, 0.7], [0.6, 0.6], [-0.4, 0.3]]), k * 10_000, 10_000)
        out.append(plant.pose)
    np.testing.assert_allclose(out[0], out[1], atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(steps=arrays(np.float64, st.tuples(st.integers(2, 12), st.just(6)),
                    elements=st.floats(-30, 30, allow_nan=False)),
       t0=st.integers(0, 10_000_000), per_robot=st.sampled_from([1, 2, 3]),
       phase=arrays(np.int64, 6, elements=st.integers(-5, 5)))
def test_compiled_edges_match_numpy(steps, t0, per_robot, phase):
    angles = np.cumsum(steps, axis=0) * 0.1
    args = (angles, t0, 100.0, 12, per_robot, phase)
    assert_same_edges(edges_between(*args), numpy_edges(*args))
