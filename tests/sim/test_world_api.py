"""World set-up errors, the sim:// port API, backend registry, wheel slip."""
import numpy as np
import pytest
import serial
from hypothesis import given, settings, strategies as st

from mitotiani_sim import backends
from mitotiani_sim.plant import Plant, Slip
from mitotiani_sim.world import World

from .plant_oracle import OraclePlant


@pytest.mark.parametrize("kwargs, word", [
    (dict(initial_poses=[[0, 0]]), "shape"),
    (dict(initial_poses=[[0, 0, 0]], names=["a/b"]), "names"),
    (dict(initial_poses=[[0, 0, 0], [1, 0, 0]], names=["x", "x"]), "distinct"),
    (dict(initial_poses=[[0, 0, 0]], backend="nope"), "unknown firmware backend"),
    (dict(initial_poses=[[0, 0, 0]], rate=0), "rate"),
])
def test_bad_world_set_ups_are_refused_by_name(robot, kwargs, word):
    with pytest.raises(ValueError, match=word):
        World(robot=robot, **kwargs)


def test_backend_registry_lists_sil_and_pil():
    assert {"sil", "pil"} <= set(backends.available())


def test_sim_port_behaves_like_a_serial_port(robot):
    with World([[0, 0, 0]], robot=robot, names=["p0"]) as world:
        port = serial.serial_for_url("sim://p0", timeout=0)
        assert port.is_open and port.read(10) == b""          # lockstep: nothing yet, no wait
        from mitotiani import protocol as P
        port.write(P.encode(P.Hello(P.FINGERPRINT)))
        world.advance(0.2)
        assert port.in_waiting > 0
        port.reset_input_buffer()
        assert port.in_waiting == 0
        port.close()
        with pytest.raises(serial.PortNotOpenError):
            port.read(1)
    with pytest.raises(serial.SerialException, match="sim://"):
        serial.serial_for_url("sim://")


def test_advance_rejects_negative_time_and_a_closed_world(robot):
    with World([[0, 0, 0]], robot=robot, names=["neg"]) as world:
        with pytest.raises(ValueError, match="dt"):
            world.advance(-0.1)
    with pytest.raises(RuntimeError, match="closed"):
        world.advance(0.1)


@settings(max_examples=10, deadline=None)
@given(steps=st.lists(st.integers(0, 70_000), min_size=1, max_size=12))
def test_advance_until_a_world_time_is_advance_by_the_difference(robot, steps):
    """Stepping to world times in µs (the camera's clock) gives the run advance() gives."""
    with World([[0, 0, 0.5]], robot=robot, names=["by_dt"], seed=4) as a, \
            World([[0, 0, 0.5]], robot=robot, names=["by_t"], seed=4) as b:
        for d_us in steps:
            a.advance(d_us * 1e-6)
            b.advance_until(b.t_us + d_us)
            assert a.t_us == b.t_us
            np.testing.assert_array_equal(a.poses(), b.poses())
        with pytest.raises(ValueError, match="back in time"):
            b.advance_until(b.t_us - 1)


@settings(max_examples=10, deadline=None)
@given(scale=st.floats(0.5, 1.0))
def test_slip_scale_shortens_the_ground_travel(robot, scale):
    def distance(slip):
        plant = Plant(robot, np.zeros((1, 3)), slip=slip)
        for k in range(100):
            plant.step(np.array([[0.6, 0.6]]), k * 10_000, 10_000)
        return plant.pose[0, 0], plant.wheel_angles()[0, 0]

    (x_ref, a_ref), (x, a) = distance(Slip()), distance(Slip(scale=scale))
    assert a == a_ref                                           # the wheel turns the same
    assert x == pytest.approx(scale * x_ref, rel=1e-9)
    assert x_ref == pytest.approx(a_ref * robot.geometry.wheel_radius_m, rel=1e-9)


def test_slip_noise_perturbs_the_path_repeatably(robot):
    def final(seed):
        plant = Plant(robot, np.zeros((1, 3)), slip=Slip(noise=0.1), rng=np.random.default_rng(seed))
        for k in range(100):
            plant.step(np.array([[0.6, 0.6]]), k * 10_000, 10_000)
        return plant.pose[0]

    assert np.array_equal(final(1), final(1))
    assert abs(final(1)[2]) > 1e-4                              # unequal wheel travel turns it


@settings(max_examples=20, deadline=None)
@given(duties=st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=5),
       frac=st.floats(0, 1, exclude_max=True), compiled=st.booleans())
def test_poses_inside_a_step_run_from_its_start_to_its_end(robot, duties, frac, compiled):
    """pose_at (what world.poses() asks) starts where the step started, ends where it
    ended, stays between the sub-steps around it, and agrees with state_at (the plant and
    its numpy oracle alike)."""
    plant = (Plant if compiled else OraclePlant)(robot, np.zeros((len(duties), 3)))
    d = np.array(duties)
    for k in range(20):                                      # get the wheels moving
        plant.step(d, k * 10_000, 10_000)
    before = plant.pose.copy()
    t0 = 200_000
    plant.step(d, t0, 10_000)
    after = plant.pose
    assert np.array_equal(plant.pose_at(t0), before)
    assert np.allclose(plant.pose_at(t0 + 10_000 - 1e-6), after, atol=1e-9)
    t = t0 + frac * 10_000
    pose = plant.pose_at(t)
    assert np.array_equal(pose, plant.state_at(t)[0])
    lo, hi = np.minimum(before, after), np.maximum(before, after)
    # 10 ms is a short arc: x, y stay inside the chord's box up to the arc's bulge.
    bulge = 0.25 * np.abs(np.diff(np.column_stack([before[:, 2], after[:, 2]]), axis=1)).ravel() \
        * np.hypot(*(after - before)[:, :2].T) + 1e-12
    assert np.all(pose[:, :2] >= lo[:, :2] - bulge[:, None]) and np.all(pose[:, :2] <= hi[:, :2] + bulge[:, None])
    assert np.all(np.abs(pose[:, 2]) <= np.pi)


def test_a_world_looks_its_sil_library_up_once_for_all_its_robots(robot, monkeypatch):
    import mitotiani.firmware.build as fw_build
    calls = []
    real = fw_build.build_sil
    monkeypatch.setattr(fw_build, "build_sil", lambda *a: calls.append(a) or real(*a))
    with World(np.zeros((5, 3)) + np.arange(5)[:, None], robot=robot) as world:
        assert len(calls) == 1
        assert len({fw.library for fw in world.backends}) == 1
    lib = real()
    with World([[0, 0, 0], [1, 0, 0]], robot=robot, backend_options={"library": lib}):
        assert len(calls) == 1                 # a library given is used as it is
