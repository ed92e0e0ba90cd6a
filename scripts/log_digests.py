"""SHA-256 of the logs (records and events) of seven short simulated runs, to show that a
change to the hot path keeps every log byte-identical: run it on the tree before and after
and diff the output. Cases: fast, faults (occlusion, link drop, perturbation), lossy link,
safety filter with contacts and walls, a 12-robot ring, no consensus, rendered frames.

    .venv/bin/python scripts/log_digests.py [case ...] > after.txt
    git archive <base> | tar -x -C /tmp/base
    PYTHONPATH=/tmp/base/host:/tmp/base/sim .venv/bin/python scripts/log_digests.py > before.txt
    diff before.txt after.txt

The tree imported is printed on stderr. Nothing here is a stored digest: a run's bytes
depend on the numpy, OpenCV and compiler builds of the machine.
"""
from __future__ import annotations

import copy
import hashlib
import sys
import tempfile
from pathlib import Path

import numpy as np

import mitotiani
import mitotiani_sim
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import parse_config, read_toml
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunLog
from mitotiani.runner.starts import random_starts
from mitotiani_sim.session import open_sim_session

print("#", mitotiani.__file__, mitotiani_sim.__file__, file=sys.stderr)
P, _, _ = read_toml(None)


def base(seconds: float, mode: str = "fast", seed: int = 3, **sim) -> dict:
    d = copy.deepcopy(P)
    d.pop("variants")
    d["experiment"].update(duration_s=seconds, seed=seed, name="c")
    d["simulation"]["pose_mode"] = mode
    d["simulation"].update(sim)
    # Short runs keep both stages: stage 1 must end before the run does.
    d["stages"]["converge_s"] = min(d["stages"]["converge_s"], seconds / 2)
    return d


def cases():
    yield "fast", base(8.0)
    d = base(10.0, seed=5, faults=[{"kind": "occlude", "agent": "r2", "t0": 2.0, "t1": 3.5},
                                  {"kind": "link_drop", "agent": "r3", "t0": 4.0, "t1": 5.5}])
    d["perturbations"] = [{"agent": 1, "t0": 6.0, "t1": 7.0, "reference": [0.0, 0.0]}]
    yield "faults", d
    yield "lossy", base(8.0, seed=7, link={"drop_prob": 0.002, "corrupt_prob": 0.002})
    d = base(8.0, seed=9, contacts=True, walls=True)
    d["safety"] = {"enabled": True}
    yield "safety", d
    d = base(6.0, seed=2)
    d["controller"]["topology"] = "ring"
    d["workspace"].update(width_m=6.0, height_m=6.0)
    d["formation"]["radius_m"] = 1.0
    d["formation"]["rotation_rate_rad_s"] = 0.2
    d["camera"]["dictionary"] = "DICT_4X4_250"
    d["robots"] = [{"name": f"r{i + 1}", "marker_id": i + 1, "port": f"sim://r{i + 1}",
                    "description": "mitotiani_v1"} for i in range(12)]
    yield "ring12", d
    d = base(8.0, seed=4)
    d["controller"]["consensus"] = False
    yield "noconsensus", d
    yield "rendered", base(5.5, mode="rendered", seed=4)


only = sys.argv[1:]
for name, data in cases():
    if only and name not in only:
        continue
    np.seterr(all="ignore")
    cfg = parse_config(data, "check")
    check_config(cfg, simulated=True)
    with tempfile.TemporaryDirectory() as tmp:
        s = open_sim_session(cfg, random_starts(cfg))
        try:
            with RunLog(Path(tmp), "c") as log:
                res = Experiment(cfg, s.source, s.observe, s.links, log, after_stop=s.after_stop,
                                 lockstep=True, time_origin=s.time_origin, world_events=s.events).run()
        finally:
            s.close()
        b = (Path(tmp) / "c.bin").read_bytes()
        e = (Path(tmp) / "c.events.jsonl").read_bytes()
        print(f"{name:12s} frames={res.frames} bin={hashlib.sha256(b).hexdigest()[:16]} "
              f"events={hashlib.sha256(e).hexdigest()[:16]} nev={e.count(10)}")
