"""The custom-formation example in docs/control.md runs as written."""
import re
from pathlib import Path

import numpy as np

DOC = Path(__file__).resolve().parents[2] / "docs" / "control.md"


def test_custom_formation_example_runs():
    block = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S).group(1)
    scope = {"t": 3.0, "xi": np.zeros((5, 2))}
    exec(compile(block, str(DOC), "exec"), scope)
    assert scope["u"].shape == (5, 2)
    value, rate = scope["eight"](1.0)
    assert value.shape == rate.shape == (2,)
