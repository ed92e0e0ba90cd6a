"""Rendered-world fixtures: the simulator's camera is the ground truth of every test."""
from __future__ import annotations

import pytest

from mitotiani.robot import load_robot
from mitotiani.vision import CameraPose, Intrinsics, PlaneMapping
from mitotiani_sim.camera import CameraModel, Renderer

N_IDS = 20


@pytest.fixture(scope="session")
def camera() -> CameraModel:
    return CameraModel.from_config()


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture(scope="session")
def renderer(camera, robot) -> Renderer:
    return Renderer(camera, range(N_IDS), robot=robot, seed=7)


@pytest.fixture(scope="session")
def mapping(camera) -> PlaneMapping:
    """The true calibration (calibration accuracy is tested on its own)."""
    return PlaneMapping(Intrinsics(camera.K, camera.dist, camera.width, camera.height),
                        CameraPose(camera.rvec, camera.t))
