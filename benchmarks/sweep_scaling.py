"""How a sweep scales with its executor: a 32-run sweep of fast-mode runs (the paper's
four robots, 60 s each as in the paper's job; 2 alphas x 2 topologies x 8 seeds).
Dask adds a fixed cost per run (its scheduler's round trip, printed as "extra per run"),
so the ratio against the pool grows as runs get shorter: `--seconds 3` shows it.

Each executor first runs a 4-run warm-up sweep (starting its workers, which import the
simulator), then the timed sweep, in rounds with the cases interleaved so that a change
of the machine's load hits them alike; the best round of each counts. Cases, each against
a baseline measured in the same run (targets from the sweep issue):
  2 local workers vs 1 (in process, --jobs 1)                     speed-up >= 1.8x
  Dask LocalCluster, 2 workers x 1 thread, vs the 2-worker pool   within 10 %
  executor overhead per run: (1 local worker - in process) / 32   <= 0.3 s
and, for scale, the round trip of a call that does nothing, per executor.
The speed-up needs two idle cores: the `uptime` load printed here says how many there were.

    .venv/bin/python benchmarks/sweep_scaling.py [--seeds N] [--seconds S] [--repeat R]
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from mitotiani.runner.executor import DaskCluster, InProcess, LocalPool
from mitotiani.sweep.run import run_sweep
from mitotiani.sweep.spec import read_sweep
from mitotiani_sim.session import open_sim_session

SWEEP = """
[set]
simulation.pose_mode = "fast"
experiment.duration_s = {seconds}
stages.converge_s = 1.0
[axes]
controller.alpha = [0.5, 1.0]
controller.topology = ["full", "ring"]
seeds = {seeds}
"""


def load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def sweep_wall(spec, executor, out: Path) -> float:
    t0 = time.perf_counter()
    result = run_sweep(spec, open_sim_session, out, executor=executor, show_progress=False)
    wall = time.perf_counter() - t0
    assert result.ran == len(result.table) and not result.failures, result.failures
    return wall


def nothing(item):
    return item


def round_trip(executor, calls: int = 64) -> float:
    """Seconds per call of a function that does nothing, after one warm-up call."""
    list(executor.outcomes(nothing, [0]))
    t0 = time.perf_counter()
    outcomes = list(executor.outcomes(nothing, range(calls)))
    wall = time.perf_counter() - t0
    assert all(o.error is None for o in outcomes)
    return wall / calls


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=8, help="seeds per cell (default 8: 32 runs)")
    p.add_argument("--seconds", type=float, default=60.0,
                   help="simulated seconds per run (default: the paper's 60)")
    p.add_argument("--repeat", type=int, default=2, help="rounds; the best of each case counts")
    args = p.parse_args()
    import dask
    import distributed
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        specs = []
        for name, seeds in (("sweep", args.seeds), ("warm_up", 1)):
            path = tmp / f"{name}.toml"
            # the warm-up runs are other runs: none of them is reused by a timed sweep
            path.write_text(SWEEP.format(seconds=args.seconds, seeds=seeds)
                            .replace("[set]", f'[set]\nexperiment.name = "{name}"'))
            specs.append(read_sweep(path))
        spec, warm_up = specs
        runs = len(spec.cells())
        print(f"{runs} runs of {args.seconds:g} s (fast mode, 4 robots); best of "
              f"{args.repeat} rounds, the cases interleaved; {load()}")
        # Dask's profiler samples every worker thread each 10 ms, taking the GIL from the
        # run: off, as docs/experiments.md advises for workers started by hand.
        with dask.config.set({"distributed.worker.profile.enabled": False}), \
                distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                         dashboard_address=None) as cluster, \
                InProcess() as inproc, LocalPool(1) as pool1, LocalPool(2) as pool2, \
                DaskCluster(cluster) as on_dask:
            cases = {"in process (--jobs 1)": inproc, "1 local worker": pool1,
                     "2 local workers": pool2, "Dask LocalCluster 2x1": on_dask}
            for k, (name, executor) in enumerate(cases.items()):
                # start the workers and import the simulator in each: a long sweep's state
                start = sweep_wall(warm_up, executor, tmp / f"warm{k}")
                print(f"  warm-up of {name:24s} {start:5.1f} s (incl. start-up)")
            walls = {name: [] for name in cases}
            for r in range(args.repeat):
                for k, (name, executor) in enumerate(cases.items()):
                    walls[name].append(sweep_wall(spec, executor, tmp / f"r{r}c{k}"))
                print(f"  round {r + 1}: " + ", ".join(f"{w[-1]:.1f}" for w in walls.values())
                      + f" s   {load()}")
            walls = {name: min(w) for name, w in walls.items()}
            for name, wall in walls.items():
                print(f"  {name:24s} {wall:6.1f} s  {wall / runs:5.3f} s/run")
            dask_call = round_trip(on_dask)
        with LocalPool(2) as pool:
            pool_call = round_trip(pool)
    in_process, one, two, cluster_wall = walls.values()
    print(f"speed-up, 2 local workers vs in process: {in_process / two:5.2f}x  (target >= 1.8x)")
    print(f"Dask LocalCluster vs 2 local workers:    {cluster_wall / two:5.2f}x the time "
          f"(target within 10 %: 0.90..1.10); extra per run "
          f"{(cluster_wall - two) / runs * 1e3:+.1f} ms")
    print(f"executor overhead per run, 1 local worker vs in process: "
          f"{(one - in_process) / runs:+.3f} s  (target <= 0.3 s)")
    print(f"round trip of an empty call: local pool {pool_call * 1e3:.2f} ms, "
          f"Dask {dask_call * 1e3:.2f} ms   {load()}")


if __name__ == "__main__":
    main()
