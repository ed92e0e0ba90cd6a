"""Each robot's pack sags under its motors' current (kernel.motors): the steady state is
the model's, a loaded robot sags more, and an ideal pack is the plant of before."""
from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import given, settings, strategies as st

from mitotiani_sim.fleet import MarkerPlacement, RobotBuild, WheelBuild
from mitotiani_sim.plant import MotorModel, Plant


def _free_rolling(robot, r_int: float, n: int = 1) -> list[RobotBuild]:
    """Robots built as described, rolling freely, each on a pack of r_int ohms."""
    wheel = WheelBuild(robot.geometry.wheel_radius_m, robot.motor)
    return [RobotBuild(wheel, wheel, robot.geometry.wheel_base_m, MarkerPlacement(), r_int)] * n


def _settle(plant: Plant, duty: float, seconds: float = 3.0) -> Plant:
    """Hold a duty for 27 mechanical time constants (J R / k^2 = 0.11 s): settled to 1e-12."""
    for j in range(int(seconds * 100)):
        plant.step(np.full((plant.n, 2), duty), j * 10_000, 10_000)
    return plant


def steady_shaft_speed(m: MotorModel, duty: float, r_int: float, load: float) -> tuple[float, float]:
    """(shaft speed, motor current) of two equal wheels at one duty on one pack: torque
    k i = b w + tc - load, circuit d V - k w = R i, pack V = E - R_int (2 d i); together a
    motor of resistance R + 2 d^2 R_int."""
    tc = m.coulomb - load
    r_eff = m.resistance_ohm + 2 * duty * duty * r_int
    w = (duty * m.battery_v - r_eff * tc / m.k) / (m.k + r_eff * m.viscous / m.k)
    return w, (m.viscous * w + tc) / m.k


@settings(max_examples=30, deadline=None)
@given(duty=st.floats(0.4, 1.0), r_int=st.floats(0.0, 2.0), load=st.floats(-3e-4, 0.0))
def test_the_pack_sags_to_the_models_steady_state(robot, duty, r_int, load):
    plant = Plant(robot, np.zeros((1, 3)), builds=_free_rolling(robot, r_int))
    plant.load[:] = load                       # a torque against the motion, at the shaft
    _settle(plant, duty)
    w, i = steady_shaft_speed(plant.model, duty, r_int, load)
    np.testing.assert_allclose(plant.x[:, 1], w, rtol=1e-6)
    np.testing.assert_allclose(plant.x[:, 0], i, rtol=1e-6)


def test_sag_slows_the_wheels_and_more_so_under_load(robot):
    speeds = {}
    for r_int in (0.0, robot.motor.battery_internal_ohm):
        for load in (0.0, -2e-4):
            plant = Plant(robot, np.zeros((1, 3)), builds=_free_rolling(robot, r_int))
            plant.load[:] = load
            speeds[r_int, load] = _settle(plant, 0.8).wheel_speeds()[0, 0]
    r = robot.motor.battery_internal_ohm
    assert speeds[r, 0.0] < speeds[0.0, 0.0]
    assert speeds[0.0, 0.0] - speeds[r, 0.0] < speeds[0.0, -2e-4] - speeds[r, -2e-4]


def test_an_ideal_pack_is_the_plant_without_builds(robot):
    """Zero internal resistance and free tyres: bit for bit the nominal plant."""
    ideal = _settle(Plant(robot, np.zeros((2, 3)), builds=_free_rolling(robot, 0.0, 2)), 0.7, 0.5)
    plain = _settle(Plant(robot, np.zeros((2, 3))), 0.7, 0.5)
    np.testing.assert_array_equal(ideal.x, plain.x)
    np.testing.assert_array_equal(ideal.pose, plain.pose)


def test_rolling_resistance_is_a_friction_torque_of_the_wheel(robot):
    """A tyre of C_rr loses C_rr N R at the wheel, N its share of the weight."""
    c_rr = 0.05
    slow = WheelBuild(robot.geometry.wheel_radius_m, robot.motor, c_rr)
    free = WheelBuild(robot.geometry.wheel_radius_m, robot.motor)
    build = RobotBuild(slow, free, robot.geometry.wheel_base_m, MarkerPlacement())
    plant = _settle(Plant(robot, np.zeros((1, 3)), builds=[build]), 0.8)
    m, gear = plant.model, robot.encoder.gear_ratio
    weight = 9.80665 * robot.motor.load_inertia_kg_m2 / robot.geometry.wheel_radius_m ** 2
    extra = c_rr * weight * robot.geometry.wheel_radius_m / (gear * robot.motor.gear_efficiency)
    expect = MotorModel(**{**dataclasses.asdict(m), "coulomb": m.coulomb + extra}).steady_speed(0.8)
    np.testing.assert_allclose(plant.x[0, 1], expect, rtol=1e-6)
    np.testing.assert_allclose(plant.x[1, 1], m.steady_speed(0.8), rtol=1e-9)   # the free one
    assert plant.x[0, 1] < plant.x[1, 1]
