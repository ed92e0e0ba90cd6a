"""Run every run of a config (through an executor: in this process, on local processes or
a Dask cluster, runner.executor), then write the results folder:

  results/
    config.toml, versions.json      the inputs, to repeat the job
    logs/<run>.bin|.meta.json|.events.jsonl   written as the run goes (runner.log)
    logs/<run>.csv|.parquet         the same log exported by the report
    table.md, table.csv             error norms (report.table)
    trajectories.png, error_norm.png, perturbation.png
    video.mp4                       ~10 s of one run, desired and measured positions drawn
"""
from __future__ import annotations

import json
import logging
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Callable

import numpy as np

from mitotiani.report import write_report
from mitotiani.report.video import AnnotatedVideo, topdown_video
from mitotiani.runner.config import ExperimentConfig, config_to_dict
from mitotiani.runner.executor import Executor, InProcess
from mitotiani.runner.experiment import Experiment, FrameSource, LiveHook, Observer, RunResult
from mitotiani.runner.log import RunLog, read_run, versions
from mitotiani.runner.progress import Progress
from mitotiani.runner.runs_bar import RunsBar
from mitotiani.runner.starts import random_starts

# The operator hears of notable events through logging; the events file has them all.
_events = logging.getLogger("mitotiani.events")
VIDEO_SECONDS = 10.0
# Events worth telling the operator while the run goes on (the log has every event).
NOTABLE = {"marker_lost", "marker_found", "link_lost", "link_reconnecting", "link_failed",
           "interrupted", "source_ended"}


@dataclass
class Session:
    """What a run needs from the world it drives (real or simulated)."""
    source: FrameSource
    observe: Observer
    links: Any                                   # mitotiani.links.fleet.LinkManager
    lockstep: bool
    mode: dict[str, Any]                         # recorded in the meta: real/sim, backend...
    after_stop: Callable[[], None] | None = None
    # floor points (n, 2) at height z -> pixels (n, 2); None when frames are not images
    project: Callable[[np.ndarray, float], np.ndarray] | None = None
    close: Callable[[], None] = lambda: None
    sim: Any = None                              # simulation: the world (true state), for tests
    time_origin: float | None = None             # source time of t = 0 (None: first frame)
    events: Callable[[], list[dict]] | None = None   # the world's own events (contacts), drained per frame


# open_session(run config, start poses) -> Session, connected and ready to run
SessionFactory = Callable[[ExperimentConfig, np.ndarray], Session]


@dataclass
class SuiteResult:
    out: Path
    results: list[RunResult] = field(default_factory=list)
    outputs: dict[str, Path] = field(default_factory=dict)


def run_meta(run: ExperimentConfig, starts: np.ndarray, mode: dict[str, Any]) -> dict[str, Any]:
    return {"run": run.name, "robots": [r.name for r in run.robots], "seed": run.seed,
            "config": config_to_dict(run), "mode": mode, "starts": starts.tolist(),
            "perturbations": [{"agent": p.agent, "t0": p.t0, "t1": p.t1,
                               "reference": list(p.reference)} for p in run.perturbations],
            "versions": versions()}


class _VideoHook:
    """Records the camera view of the first VIDEO_SECONDS of a run."""

    def __init__(self, path: Path, run: ExperimentConfig, project):
        self.path, self.run, self.project = path, run, project
        self.video: AnnotatedVideo | None = None
        self.height = float(np.mean([r.description.geometry.height_m for r in run.robots]))

    def __call__(self, t: float, observation: Any, desired: np.ndarray, measured: np.ndarray):
        image = getattr(observation, "image", None)      # a camera Frame; fast mode: poses
        if image is None:
            return
        if self.video is None:
            h, w = image.shape[:2]
            self.video = AnnotatedVideo(self.path, self.run.camera.fps, (w, h), VIDEO_SECONDS)
        if not self.video.full:
            self.video.add(image, t, self.project(desired, self.height),
                           self.project(measured, self.height), [r.name for r in self.run.robots])

    def close(self) -> bool:
        if self.video is None:
            return False
        self.video.close()
        return True


class _Teller:
    """Prints notable events on stderr; a link coming back only after it was lost."""

    def __init__(self):
        self.lost: set[str] = set()

    def __call__(self, event: dict) -> None:
        kind, robot = event["kind"], event.get("robot")
        if kind == "link_lost":
            self.lost.add(robot)
        back = kind == "link_ready" and robot in self.lost
        if kind in NOTABLE or back:
            self.lost.discard(robot if back else None)
            who = f" {robot}" if robot else ""
            _events.warning("\n  t = %.2f s%s: %s %s", event["t"], who, kind,
                            event.get("detail") or "")


def run_one(run: ExperimentConfig, open_session: SessionFactory, log_dir: Path, *,
            video: Path | None = None, show_progress: bool = True,
            label: str = "", live: LiveHook | None = None) -> RunResult:
    starts = random_starts(run)
    session = open_session(run, starts)
    hook = _VideoHook(video, run, session.project) if video and session.project else None
    progress = Progress(run.duration_s, label or run.name, enabled=show_progress)
    try:
        with RunLog(log_dir, run.name) as log:
            log.write_meta(run_meta(run, starts, session.mode))
            exp = Experiment(run, session.source, session.observe, session.links, log,
                             on_frame=hook, progress=progress.update,
                             on_event=_Teller() if show_progress else None,
                             after_stop=session.after_stop, lockstep=session.lockstep,
                             time_origin=session.time_origin, live=live,
                             world_events=session.events)
            result = exp.run()
    finally:
        progress.close()
        if hook is not None and not hook.close():
            hook = None
        session.close()
    if video is not None and hook is None:
        topdown_video(read_run(log_dir, run.name), video, VIDEO_SECONDS)
    return result


@dataclass(frozen=True)
class RunTask:
    """One run as an executor ships it: everything in it pickles (the session factory is
    a module-level function of the simulator plugin)."""
    run: ExperimentConfig
    open_session: SessionFactory
    log_dir: Path
    video: Path | None = None
    show_progress: bool = True
    label: str = ""
    live: LiveHook | None = None                 # in-process runs only (it holds a server)


def perform_run(task: RunTask) -> RunResult:
    return run_one(task.run, task.open_session, task.log_dir, video=task.video,
                   show_progress=task.show_progress, label=task.label, live=task.live)


def _report_partial(out: Path, log_dir: Path, names: list[str]) -> None:
    runs = []
    for name in names:
        try:
            runs.append(read_run(log_dir, name))
        except (OSError, ValueError):
            continue
    runs = [r for r in runs if len(r.t)]
    if runs:
        write_report(out, runs)


def run_suite(cfg: ExperimentConfig, open_session: SessionFactory, out: str | Path, *,
              config_text: str | None = None, show_progress: bool = True,
              video_run: str | None = None, executor: Executor | None = None,
              live: LiveHook | None = None) -> SuiteResult:
    """Run every variant of `cfg` on `executor` (default: one after the other in this
    process), then write the report; the video shows `video_run` (default: the first run).
    The first run that fails stops the job with its exception. `live` (the operator's
    page) watches every run, so its runs go one at a time in this process."""
    out = Path(out)
    log_dir = out / "logs"
    log_dir.mkdir(parents=True, exist_ok=True)
    if config_text is not None:
        (out / "config.toml").write_text(config_text)
    elif cfg.source and Path(cfg.source).is_file():
        shutil.copyfile(cfg.source, out / "config.toml")
    (out / "versions.json").write_text(json.dumps(versions(), indent=2) + "\n")
    runs = cfg.runs()
    video_run = video_run or runs[0].name
    executor = InProcess() if executor is None or live is not None else executor
    # Several runs in flight: one line per finished run instead of per-frame bars.
    per_frame = show_progress and not executor.parallel
    tasks = [RunTask(run, open_session, log_dir, out / "video.mp4" if run.name == video_run
                     else None, per_frame, f"[{k + 1}/{len(runs)}] {run.name}", live)
             for k, run in enumerate(runs)]
    bar = RunsBar(len(tasks), enabled=show_progress and executor.parallel)
    results: list[RunResult | None] = [None] * len(tasks)
    try:
        for outcome in executor.outcomes(perform_run, tasks):
            if outcome.error is not None:
                raise outcome.error
            result = results[outcome.index] = outcome.value
            bar.finished(f"{tasks[outcome.index].label}: {result.frames} frames, "
                         f"{result.t_end:.1f} s")
    except KeyboardInterrupt:
        # Ctrl-C: the robots are stopped and the logs complete; report what did run.
        # In this process the runs went in order, so the one under way is the first
        # without a result; on several processes any run may have started.
        under_way = len(runs) if executor.parallel else \
            next((k for k, r in enumerate(results) if r is None), len(runs) - 1) + 1
        _report_partial(out, log_dir, [run.name for run in runs[:under_way]])
        raise
    finally:
        bar.close()
    suite = SuiteResult(out, results=list(results))
    suite.outputs = write_report(out, [read_run(log_dir, r.name) for r in runs])
    if (out / "video.mp4").is_file():
        suite.outputs["video"] = out / "video.mp4"
    return suite
