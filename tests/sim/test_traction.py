"""Contacts load the motors (Plant.hold, plant/traction.py): a tyre that slides on the
floor because its body is held or pushed feels the floor's kinetic friction, and the
real firmware's PID answers it."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mitotiani_sim.contacts import Contacts
from mitotiani_sim.plant import Plant
from mitotiani_sim.plant.traction import start_traction
from mitotiani_sim.world import World

from .helpers import FRAME_S, LockstepHost


def test_a_held_body_loads_its_wheels_against_the_drive_up_to_the_tyres_grip(robot):
    plant = Plant(robot, np.array([[0, 0, 0.0], [1, 0, np.pi / 2], [2, 0, 0.0]]))
    capacity = plant.traction_limit
    # Robot 0 held back 2 mm, robot 1 pushed sideways, robot 2 free.
    plant.hold(np.array([0, 1]), np.array([[-0.002, 0.0], [0.002, 0.0]]), 0.01)
    np.testing.assert_allclose(plant.load[:2], -capacity[:2])        # slides fast: full grip
    np.testing.assert_allclose(plant.load[2:4], 0.0, atol=1e-18)     # sideways: no motor load
    assert np.all(plant.load[4:] == 0.0)
    plant.hold(np.zeros(0, int), np.zeros((0, 2)), 0.01)            # the contact is over
    assert np.all(plant.load == 0.0)


@settings(max_examples=30, deadline=None)
@given(shift=st.floats(-0.01, 0.01), heading=st.floats(-3.1, 3.1))
def test_the_load_opposes_the_slide_and_never_exceeds_the_grip(robot, shift, heading):
    plant = Plant(robot, np.array([[0.0, 0.0, heading]]))
    capacity = plant.traction_limit
    plant.hold(np.array([0]), np.array([[shift * np.cos(heading), shift * np.sin(heading)]]), 0.01)
    assert np.all(np.abs(plant.load) <= capacity * (1 + 1e-12))
    assert np.all(plant.load * shift >= 0)       # pushed back: a torque backwards, and so on


def _hosts(world, n):
    hosts = [LockstepHost(world, i) for i in range(n)]
    for h in hosts:
        h.hello()
    return hosts


def _drive(world, hosts, setpoints, seconds):
    """Stream setpoints (None: nothing) frame by frame; per frame the poses, currents,
    duties and wheel speeds of every robot."""
    out = {"pose": [], "current": [], "duty": [], "speed": [], "angle": []}
    for _ in range(int(round(seconds / FRAME_S))):
        for h, sp in zip(hosts, setpoints):
            if sp is not None and h.signing.signer is not None:
                h.seq = (h.seq + 1) & 0xFF
                h.port.write(h.signing.setpoint(*sp, seq=h.seq))
        world.advance(FRAME_S)
        for h in hosts:
            h.signing.read(h.port.read(4096))
        out["pose"].append(world.poses())
        out["current"].append(world.plant.currents().copy())
        out["duty"].append(world.duties())
        out["speed"].append(world.wheel_speeds())
        out["angle"].append(world.wheel_angles())
    return {k: np.array(v) for k, v in out.items()}


def test_a_robot_driving_into_a_wall_draws_the_current_of_its_tyres_grip(robot):
    r = robot.geometry.body_radius_m
    with World([[0.2, 0.0, 0.0]], robot=robot, seed=2,
               contacts=Contacts(r, walls=(1.0, 1.0), robots=False)) as world:
        hosts = _hosts(world, 1)
        _drive(world, hosts, [None], 0.3)
        free = _drive(world, hosts, [(10.0, 10.0)], 0.7)      # settled at 10 rad/s by 0.4 s
        pressed = _drive(world, hosts, [(10.0, 10.0)], 2.0)   # at the wall from ~0.9 s
        capacity = world.plant.traction_limit
    late = slice(-30, None)
    # Held at the wall, the wheels keep turning at the setpoint: the encoders count travel
    # that does not happen, and the PID pays for the tyres' sliding friction.
    assert np.ptp(pressed["pose"][late, 0, 0]) < 1e-9
    np.testing.assert_allclose(pressed["speed"][late].mean(axis=0), 10.0, rtol=0.01)
    assert np.ptp(pressed["angle"][late]) > 5.0
    m = world.plant.model
    rise = pressed["current"][late].mean(axis=0) - free["current"][-6:].mean(axis=0)
    np.testing.assert_allclose(rise[0], capacity[:2] / m.k, rtol=0.05)
    duty_rise = pressed["duty"][late].mean(axis=0) - free["duty"][-6:].mean(axis=0)
    np.testing.assert_allclose(duty_rise[0], capacity[:2] / m.k * m.resistance_ohm / m.battery_v, rtol=0.1)


def test_head_on_robots_never_overlap_both_stop_and_both_strain(robot):
    r = robot.geometry.body_radius_m
    with World([[-0.25, 0.0, 0.0], [0.25, 0.0, np.pi]], robot=robot, seed=3,
               contacts=Contacts(r)) as world:
        hosts = _hosts(world, 2)
        _drive(world, hosts, [None, None], 0.3)
        free = _drive(world, hosts, [(8.0, 8.0)] * 2, 0.5)
        met = _drive(world, hosts, [(8.0, 8.0)] * 2, 2.5)
    gap = np.hypot(*(met["pose"][:, 0, :2] - met["pose"][:, 1, :2]).T)
    assert gap.min() >= 2 * r * (1 - 1e-9)
    late = slice(-30, None)
    assert np.ptp(met["pose"][late, :, :2], axis=0).max() < 1e-9     # both stopped
    assert np.all(met["current"][late].mean(axis=0) > 1.5 * free["current"][-6:].mean(axis=0))


def test_a_pushed_idle_robot_skids_its_gearbox_holds_its_wheels(robot):
    """An idle robot (motors off) pushed along its heading: the tyres' grip on the shaft
    (3.1e-4 N m through the 78:1 gearbox) is below the motor's friction (4e-4 N m), so its
    wheels do not turn and its tyres skid; its pusher strains."""
    r = robot.geometry.body_radius_m
    with World([[-0.3, 0.0, 0.0], [0.0, 0.0, 0.0]], robot=robot, seed=4,
               contacts=Contacts(r)) as world:
        hosts = _hosts(world, 2)
        _drive(world, hosts, [None, None], 0.3)
        free = _drive(world, hosts, [(8.0, 8.0), None], 0.4)
        push = _drive(world, hosts, [(8.0, 8.0), None], 2.0)
        load = world.plant.load.copy()
    assert push["pose"][-1, 1, 0] > 0.05                      # pushed ahead
    assert np.abs(push["angle"][:, 1]).max() == 0.0           # its wheels never turned
    assert np.all(load[2:] > 0)                               # dragged forwards
    assert np.all(push["current"][-30:, 0].mean(axis=0) > 1.5 * free["current"][-6:, 0].mean(axis=0))


def test_free_wheels_roll_without_slip_where_the_tyres_can_carry_a_start(robot):
    """The reference robot's full-duty start needs less traction than its tyres have
    (the plant rolls free wheels); a slippery floor that could not is said, not hidden."""
    needed, grip = start_traction(robot)
    assert 0 < needed < grip
    icy = dataclasses.replace(robot, tyre=dataclasses.replace(robot.tyre, floor_friction=0.1))
    with pytest.warns(UserWarning, match="floor_friction"):
        Plant(icy, np.zeros((1, 3)))
