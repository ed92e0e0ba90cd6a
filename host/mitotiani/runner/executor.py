"""Where runs run: in this process, in a pool of local processes, or on a Dask cluster.

A run is a pure function of its resolved config and seed (docs/experiments.md), so the
executor only decides where the work happens, never what it writes: a run's log files are
the same bytes whichever executor ran it. Every executor takes a module-level function and
its arguments (both picklable) and hands back the outcomes as the runs finish.
"""
from __future__ import annotations

import multiprocessing
import os
import pickle
import traceback
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

CLUSTER_EXTRA = "pip install 'mitotiani[cluster]'"


@dataclass
class Outcome:
    """What one call came back with: its value, or the exception it raised."""
    index: int
    value: Any = None
    error: BaseException | None = None


class Executor:
    """Runs `fn(item)` for every item; `outcomes` yields them in the order they finish."""
    parallel = False           # several runs in flight at once (no per-frame progress bars)

    def outcomes(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Outcome]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class RunFailed(RuntimeError):
    """An exception of a run in another process that could not be sent back as itself
    (its class does not pickle); the message keeps its type, text and traceback."""


def _call_portably(fn: Callable[[Any], Any], item: Any) -> Any:
    """fn(item) in a worker; an exception that would not survive the trip back (pickle)
    is replaced by a RunFailed that says what it was."""
    try:
        return fn(item)
    except Exception as exc:
        try:
            pickle.loads(pickle.dumps(exc))
        except Exception:                   # noqa: BLE001 - any failure to round-trip
            raise RunFailed(f"{type(exc).__name__}: {exc}\n"
                            f"{''.join(traceback.format_exception(exc))}") from None
        raise


class InProcess(Executor):
    """One run after the other in this process: real robots, `--jobs 1`, debugging.
    Ctrl-C reaches the run under way, which stops the robots and closes its log."""

    def outcomes(self, fn, items):
        for k, item in enumerate(items):
            try:
                yield Outcome(k, fn(item))
            except KeyboardInterrupt:
                raise
            except Exception as exc:        # noqa: BLE001 - handed to the caller to judge
                yield Outcome(k, error=exc)


class _FutureExecutor(Executor):
    """Shared by the pools whose futures follow concurrent.futures."""
    parallel = True

    def _submit(self, fn, item):
        raise NotImplementedError

    def _as_completed(self, futures):
        return as_completed(futures)

    def outcomes(self, fn, items):
        pending = {self._submit(fn, item): k for k, item in enumerate(items)}
        try:
            for future in self._as_completed(list(pending)):
                k = pending.pop(future)
                try:
                    yield Outcome(k, future.result())
                except Exception as exc:  # noqa: BLE001
                    yield Outcome(k, error=exc)
        finally:
            for future in pending:            # Ctrl-C, or the caller stopped early
                future.cancel()


# What the fork server imports once for all its workers: the runner, not the calling
# script (whose top level may not be guarded by `if __name__ == "__main__"`).
_WORKER_PRELOAD = ["mitotiani.runner.suite"]


class LocalPool(_FutureExecutor):
    """`jobs` worker processes on this machine. They start from a fork server, not a fork
    of this process, so they inherit none of its threads (progress bars, log writers)."""

    def __init__(self, jobs: int):
        self.jobs = jobs
        if os.name == "posix":
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload(_WORKER_PRELOAD)
        else:
            context = multiprocessing.get_context("spawn")
        self._pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context)

    def _submit(self, fn, item):
        return self._pool.submit(_call_portably, fn, item)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskCluster(_FutureExecutor):
    """The workers of a Dask distributed scheduler (`address`, e.g. tcp://host:8786, or a
    cluster object such as a LocalCluster or dask-jobqueue's SLURMCluster)."""

    def __init__(self, address: Any):
        try:
            import distributed
        except ImportError as exc:
            raise ExecutorError(f"running on a Dask cluster needs the distributed package: "
                                f"{CLUSTER_EXTRA}") from exc
        self._distributed = distributed
        try:
            self._client = distributed.Client(address, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ExecutorError(f"cannot reach the Dask scheduler at {address}: {exc}") from exc

    def _submit(self, fn, item):
        # pure=False: two runs with equal arguments are still two runs (never deduplicated)
        return self._client.submit(_call_portably, fn, item, pure=False)

    def _as_completed(self, futures):
        return self._distributed.as_completed(futures, loop=self._client.loop)

    def close(self) -> None:
        self._client.close()


class ExecutorError(RuntimeError):
    """The executor asked for cannot be set up; the message says what to do."""


def default_jobs() -> int:
    """Every core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:          # not Linux
        return os.cpu_count() or 1


def make_executor(*, jobs: int | None = None, cluster: Any = None,
                  runs: int | None = None) -> Executor:
    """The executor of `--jobs N` / `--cluster ADDRESS`: a cluster when one is named, else
    `jobs` local processes (default: every core, at most one per run of the job), in this
    process for one job."""
    if cluster is not None:
        return DaskCluster(cluster)
    if jobs is None:
        jobs = min(default_jobs(), runs or default_jobs())
    if jobs < 1:
        raise ExecutorError(f"--jobs must be at least 1, got {jobs}")
    return InProcess() if jobs == 1 else LocalPool(jobs)
