import pytest

from mitotiani.firmware import build_sil

from sil_robot import load


@pytest.fixture(scope="session")
def sil_lib():
    return load(build_sil())
