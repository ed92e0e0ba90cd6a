"""mitotiani.compiled, the one way the project compiles its loops: where numba has nowhere
to cache (a read-only install and home, where it raises at import), every compiled module
still loads, compiling in memory, and computes."""
from __future__ import annotations

import subprocess
import sys

import pytest

READ_ONLY = """
import numba.core.caching as caching
def read_only(self):
    raise OSError("read-only")
caching._CacheLocator.ensure_cache_path = read_only
"""


@pytest.mark.parametrize("module", ["mitotiani.control.step_kernel", "mitotiani_sim.plant.kernel",
                                    "mitotiani_sim.contacts"])
def test_each_compiled_module_loads_where_numba_cannot_cache(module):
    if module.startswith("mitotiani_sim"):
        pytest.importorskip("mitotiani_sim")
    done = subprocess.run([sys.executable, "-c", READ_ONLY + f"import {module}\nprint('ok')"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


def test_the_control_step_computes_where_numba_cannot_cache():
    script = READ_ONLY + """
import json
import numpy as np
from mitotiani.control import ConsensusController, paper_circle, topology
from mitotiani.control.step import ControlStep
step = ControlStep(ConsensusController(paper_circle(4), topology.ring(4), 0.25))
print(json.dumps(step(1.0, np.zeros((4, 3))).left.tolist()))
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert len(done.stdout.strip().strip("[]").split(",")) == 4
