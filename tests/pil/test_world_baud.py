"""A PIL world builds the AVR image for the baud of the robot description it is given
(the runner's simulated session passes only the description), unless the backend
options name a baud or an image."""
from __future__ import annotations

import dataclasses

import pytest

from mitotiani.robot import load_robot
from mitotiani_sim.world import World

from .test_harness import byte_time_s


def _robot_at(baud: int):
    robot = load_robot()
    return dataclasses.replace(robot, link=dataclasses.replace(robot.link, baud=baud))


def _uart_baud(world: World) -> float:
    world.advance(0.02)                  # two control periods: the UART is configured by now
    return 10 / byte_time_s(world.backends[0])


def test_the_image_follows_the_description_baud():
    assert load_robot().link.baud != 57600
    with World([[0, 0, 0]], robot=_robot_at(57600), backend="pil", names=["baud-desc"]) as world:
        assert _uart_baud(world) == pytest.approx(57600, rel=0.025)     # U2X divisor: 2.1 % off


def test_an_explicit_baud_option_wins_over_the_description():
    with World([[0, 0, 0]], robot=_robot_at(57600), backend="pil", names=["baud-opt"],
               backend_options={"baud": 19200}) as world:
        assert _uart_baud(world) == pytest.approx(19200, rel=0.005)


def test_sil_accepts_the_description_and_ignores_it():
    with World([[0, 0, 0]], robot=_robot_at(57600), backend="sil", names=["baud-sil"]) as world:
        world.advance(0.05)
        assert world.stats(0).ticks == 5
