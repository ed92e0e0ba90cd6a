import pytest

from mitotiani.robot import load_robot
from mitotiani_sim.world import World

BACKENDS = ["sil", "pil"]


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture(params=BACKENDS)
def backend(request):
    return request.param


@pytest.fixture
def world(robot, backend):
    with World([[0.0, 0.0, 0.0]], robot=robot, names=[f"solo-{backend}"], backend=backend,
               robot_ids=[7], seed=3) as w:
        yield w
