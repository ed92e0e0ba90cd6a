"""The sweep tests' helpers (sweepcases) on the path, and a small Dask LocalCluster shared
by the tests that ask for it."""
import logging
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parent))


@pytest.fixture(scope="session")
def local_cluster():
    import distributed     # in the dev extra: CI runs these tests on a real cluster
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None,
                                  silence_logs=logging.WARNING) as cluster:  # no INFO chatter
        yield cluster
